// The live view's logic without DDS: the scene state as JSON for the web page, the push throttle,
// the real-time factor estimate, and the loopback HTTP + WebSocket server that carries them.
//
// JSON sent to the page (SI units, world frame, z up; null where nothing has arrived yet):
//   {"type": "snapshot" | "state", "vehicle_id", "tick" and "sim_time_s" (of sim/clock),
//    "rtf" (real-time factor), "ended" (end-of-run seen), "static_version",
//    "vehicle":   {"tick", "time_s", "x", "y", "z", "yaw", "vx", "vy", "vz", "motors_cut"},
//    "target":    {"tick", "time_s", "x", "y", "yaw", "vx", "vy", "finished"},
//    "distance_m": horizontal vehicle-target distance,
//    "beams":     {"tick", "range_max_m", "list": [{"name", "hit", "x0", "y0", "x1", "y1",
//                  "range_m"} x 8]},
//    "avoidance": {"tick", "fx", "fy", "rep_x", "rep_y", "vor_x", "vor_y", "w", "avoid_mode",
//                  "obstacle_found", "closest_m"},
//    "setpoint":  {"x", "y", "z"},  "stage": {"name", "reason"},
//   and, in a snapshot only (sent to a new client and whenever these change; they change once
//   a run, so a state does not repeat them):
//    "obstacles": [[x, y, size], ...]  occupied cells projected on the ground, deduplicated,
//    "path":      {"planner", "x": [...], "y": [...]}}
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "client_limits.hpp"

namespace uav::viewer {

struct VehicleView {
  std::int64_t tick = 0;
  double time_s = 0.0;
  std::array<double, 3> position_m{};
  std::array<double, 3> velocity_mps{};
  double yaw_rad = 0.0;
  double roll_rad = 0.0, pitch_rad = 0.0;  // the 3D view's attitude (the page draws the yaw)
  bool motors_cut = false;
};

struct TargetView {
  std::int64_t tick = 0;
  double time_s = 0.0;
  double x_m = 0.0, y_m = 0.0;
  double z_m = 0.0;  // the ground under the person
  double vx_mps = 0.0, vy_mps = 0.0;
  double yaw_rad = 0.0;
  bool finished = false;
};

struct BeamView {
  bool hit = false;
  double range_m = 0.0;
  // World frame; the page draws their horizontal projection.
  std::array<double, 3> origin_m{};
  std::array<double, 3> end_m{};  // hit point, or the end of the range
};

struct BeamsView {
  std::int64_t tick = 0;
  double time_s = 0.0;
  double range_max_m = 0.0;
  std::array<BeamView, 8> beams{};  // N, S, E, W, NE, NW, SE, SW (the IDL's order)
};

struct AvoidanceView {
  std::int64_t tick = 0;
  std::array<double, 2> force{}, repulsive{}, vortex{};
  double blend_weight = 0.0;
  bool avoid_mode = false;
  bool obstacle_found = false;
  double closest_distance_m = -1.0;
};

// One occupied cell of the map seen from above: centre and edge length.
struct Cell {
  double x_m = 0.0, y_m = 0.0, size_m = 0.0;
};

// Everything the page draws. Thread-safe: the DDS listeners set, the push thread reads.
class Scene {
 public:
  explicit Scene(std::uint32_t vehicle_id = 0) : vehicle_id_(vehicle_id) {}

  void set_vehicle(const VehicleView& v);
  void set_target(const TargetView& t);
  void set_beams(const BeamsView& b);
  void set_avoidance(const AvoidanceView& a);
  void set_setpoint(const std::array<double, 3>& p);
  void set_stage(const std::string& stage, const std::string& reason);
  // Projects nothing itself: takes cells already on the ground plane and drops duplicates
  // (the same column seen at several heights), keeping the first.
  void set_obstacles(const std::vector<Cell>& cells);
  void set_path(const std::string& planner, const std::vector<double>& x_m,
                const std::vector<double>& y_m);
  void set_progress(std::int64_t tick, double sim_time_s, double real_time_factor);
  void set_ended();

  // The whole scene (what a newly connected page needs).
  std::string snapshot_json() const;
  // Only what changes every tick, plus static_version so the page knows what it holds.
  std::string state_json() const;

  // Bumped by every change, so the pusher can skip a push when nothing happened.
  std::uint64_t version() const;
  // Bumped only when the obstacles or the path change.
  std::uint64_t static_version() const;
  bool ended() const;

  // What changes every tick. A push copies it out under the lock and serialises it outside, so
  // a listener never waits for JSON to be written.
  struct State {
    std::uint64_t version = 0, static_version = 0;
    std::int64_t tick = -1;
    double sim_time_s = 0.0;
    std::optional<double> rtf;
    bool ended = false;
    std::optional<VehicleView> vehicle;
    std::optional<TargetView> target;
    std::optional<BeamsView> beams;
    std::optional<AvoidanceView> avoidance;
    std::optional<std::array<double, 3>> setpoint;
    std::optional<std::pair<std::string, std::string>> stage;
  };
  // Set once a run and large (thousands of cells, thousands of waypoints): built outside the
  // lock, then shared read-only, never copied under it.
  struct Path {
    std::string planner;
    std::vector<double> x_m, y_m;
  };

  // Copies of what the views hold (the Foxglove scene is built from them).
  State state() const;
  std::shared_ptr<const Path> path() const;

 private:
  std::string json_text(bool with_static) const;

  const std::uint32_t vehicle_id_;
  mutable std::mutex mutex_;
  State dynamic_;
  std::shared_ptr<const std::vector<Cell>> obstacles_ = std::make_shared<std::vector<Cell>>();
  std::shared_ptr<const Path> path_ = std::make_shared<Path>();
};

// At most one push per period of wall time: the states in between are dropped, not queued, so a
// fast lockstep run never backs up the page.
class Throttle {
 public:
  using Clock = std::chrono::steady_clock;
  explicit Throttle(Clock::duration period) : period_(period) {}
  // True (and the push is counted) when a push is allowed at `now`.
  bool allow(Clock::time_point now);
  // The earliest time the next push is allowed.
  Clock::time_point next_allowed() const { return last_ ? *last_ + period_ : Clock::time_point{}; }

 private:
  Clock::duration period_;
  std::optional<Clock::time_point> last_;
};

// Simulation seconds per wall second over a sliding window of wall time, so the figure follows
// a run that speeds up or stalls instead of averaging from the start.
class RealTimeFactor {
 public:
  using Clock = std::chrono::steady_clock;
  explicit RealTimeFactor(Clock::duration window = std::chrono::seconds(2)) : window_(window) {}
  void observe(double sim_time_s, Clock::time_point wall);
  // Empty until two observations at least 100 ms of wall time apart.
  std::optional<double> value() const;

 private:
  Clock::duration window_;
  struct Sample {
    Clock::time_point wall;
    double sim_s;
  };
  std::vector<Sample> samples_;  // oldest first, pruned to the window (plus one older sample)
};

// The host of an HTTP Host header, lower case, without the port ("[::1]" keeps its brackets).
std::string host_name(const std::string& host_header);
// True when a Host header names this machine's loopback (127.0.0.1, localhost, [::1]).
bool loopback_host(const std::string& host_header);

// HTTP + WebSocket on one port, bound to 127.0.0.1: GET / returns the page, /ws upgrades to a
// WebSocket that receives the scene. Runs its own I/O thread; every method is thread-safe.
// Refused: a Host that is not a loopback name (403), an Origin that is not a loopback one nor in
// limits.allowed_origins (403), a WebSocket past limits.max_clients (503); a client message
// larger than limits.max_message_bytes closes its connection (1009; the page sends nothing).
class Server {
 public:
  // `on_open` returns the first message for a new client (the full snapshot). Port 0 picks a
  // free port. Throws std::runtime_error when the port cannot be bound.
  Server(std::string index_html, std::uint16_t port, std::function<std::string()> on_open,
         Limits limits = {});
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::uint16_t port() const { return port_; }
  // Sends `message` to every open client, through its queue (one copy for all): a slow client's
  // queue past limits.max_queue_bytes or max_queue_messages drops its oldest messages, and a
  // message of a non-empty `key` replaces the one of the same key still queued (a newer state
  // makes an unsent one useless; the node keys states "state" and snapshots "snapshot").
  void broadcast(std::string message, std::string key = {});
  std::size_t clients() const;
  // Closes every client (going away), stops listening and joins the I/O thread.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::uint16_t port_ = 0;
};

}  // namespace uav::viewer
