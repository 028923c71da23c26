// uav_viewer: the live view, a local web page drawing the run from above as it goes.
#include <chrono>
#include <condition_variable>
#include <fstream>
#include <iostream>
#include <limits>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include "uav/paths.hpp"
#include "uav/service.hpp"
#include "uav/world.hpp"
#include "viewer.hpp"

namespace uav::viewer {
namespace {

constexpr std::uint16_t kDefaultPort = 8765;

const char* kAbout =
    "uav_viewer: the live view, a local web page drawing the run from above as it goes.\n"
    "Writes nothing on DDS; serves on 127.0.0.1 only:\n"
    "  http://127.0.0.1:PORT/       the page (a 2D top view)\n"
    "  ws://127.0.0.1:PORT/ws       the scene as JSON, at most 20 pushes per second\n"
    "  http://127.0.0.1:PORT/state  the current scene as JSON, once\n"
    "Not a role of the scenario: it announces nothing and answers no readiness nor tick, and its\n"
    "readers are best effort (QoS profile 'view'), so no writer ever waits for it; its process\n"
    "still takes CPU (on 2 cores a lockstep run went about 9 % slower beside it). Prints\n"
    "'viewer: http://127.0.0.1:PORT/' once listening. Waits for data when started before a run;\n"
    "exits after the end-of-run marker (final state pushed) or on SIGINT/SIGTERM.\n";
const char* kPortHelp =
    "  --port N         HTTP and WebSocket port on 127.0.0.1 (default 8765; 0: a free one)\n";

using Clock = std::chrono::steady_clock;

// 20 pushes per second at most: smooth enough to watch, and a lockstep run at thousands of
// ticks per second costs the page no more than a realtime one.
constexpr auto kPushPeriod = std::chrono::milliseconds(50);
// After the end marker, samples of the last ticks on other topics may still be in flight.
constexpr auto kEndGrace = std::chrono::milliseconds(200);

std::string read_page() {
  const std::string path = paths::data_file("web/index.html");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot read the viewer page");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// Occupied leaves seen from above (x, y, edge); Scene::set_obstacles drops the duplicates.
std::vector<Cell> footprint(const octomap::OcTree& map) {
  std::vector<Cell> cells;
  for (auto it = map.begin_leafs(), end = map.end_leafs(); it != end; ++it) {
    if (map.isNodeOccupied(*it)) cells.push_back({it.getX(), it.getY(), it.getSize()});
  }
  return cells;
}

template <std::size_t N>
std::array<double, 2> xy(const std::array<double, N>& a) {
  return {a[0], a[1]};
}

class ViewerService final : public service::Service {
 public:
  ViewerService(const ServiceOptions& o, std::uint16_t port)
      : Service("viewer", o, service::Kind::kPassive, service::ReaderQos::kView),
        id_(o.scenario.run.vehicle_id),
        scene_(id_),
        port_(port) {}

 private:
  void before_open() override {
    server_.emplace(read_page(), port_, [this] { return scene_.snapshot_json(); });
  }

  int loop() override {
    Server& server = *server_;
    std::cout << "viewer: http://127.0.0.1:" << server.port() << "/" << std::endl;
    Throttle throttle(kPushPeriod);
    std::uint64_t pushed = 0, pushed_static = 0;
    std::optional<Clock::time_point> ended_at;
    while (true) {
      decode_map();
      const bool stop = stopping();
      if (!ended_at && scene_.ended()) ended_at = Clock::now();
      const bool final_push = stop || (ended_at && Clock::now() - *ended_at >= kEndGrace);
      const Clock::time_point now = Clock::now();
      if (scene_.version() != pushed && (final_push || throttle.allow(now))) {
        pushed = scene_.version();
        const std::uint64_t statics = scene_.static_version();
        // The obstacles and the path go out again only when they changed.
        server.broadcast(statics != pushed_static ? scene_.snapshot_json() : scene_.state_json());
        pushed_static = statics;
      }
      if (final_push) break;
      // Until the next push is allowed, or one period when idle (that also bounds how long a
      // signal waits to be seen); woken early by the end marker or a map to decode.
      const Clock::time_point next = throttle.next_allowed();
      std::unique_lock<std::mutex> lock(wake_mutex_);
      wake_.wait_until(lock, next > now ? next : now + kPushPeriod, [&] { return woken_; });
      woken_ = false;
    }
    server.stop();
    return 0;
  }

 private:
  void wake() {
    {
      std::lock_guard<std::mutex> lock(wake_mutex_);
      woken_ = true;
    }
    wake_.notify_one();
  }

  // The map is decoded on the push thread, not in the listener: a large map takes a while and
  // the listener must hand samples over without delay.
  void decode_map() {
    std::vector<std::uint8_t> bytes;
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      if (!map_bytes_) return;
      bytes = std::move(*map_bytes_);
      map_bytes_.reset();
    }
    try {
      scene_.set_obstacles(footprint(*world::from_bytes(bytes)));
    } catch (const std::exception& e) {
      std::cerr << "uav_viewer: world/octomap not drawn: " << e.what() << std::endl;
    }
  }

  void on(const msg::SimClock& m) {
    if (m.vehicle_id() != id_) return;
    double rtf = std::numeric_limits<double>::quiet_NaN();
    {
      std::lock_guard<std::mutex> lock(rtf_mutex_);
      rtf_.observe(m.time_s(), Clock::now());
      if (auto v = rtf_.value()) rtf = *v;
    }
    scene_.set_progress(m.tick(), m.time_s(), rtf);
    if (m.end_of_run()) {
      scene_.set_ended();
      wake();
    }
  }
  void on(const msg::VehicleState& m) {
    if (m.vehicle_id() != id_) return;
    VehicleView v;
    v.tick = m.tick();
    v.time_s = m.time_s();
    v.position_m = m.position_m();
    v.velocity_mps = m.velocity_mps();
    v.yaw_rad = m.euler_rad()[2];
    v.motors_cut = m.motors_cut();
    scene_.set_vehicle(v);
  }
  void on(const msg::TargetState& m) {
    if (m.vehicle_id() != id_) return;
    TargetView t;
    t.tick = m.tick();
    t.time_s = m.time_s();
    t.x_m = m.position_m()[0];
    t.y_m = m.position_m()[1];
    t.vx_mps = m.velocity_mps()[0];
    t.vy_mps = m.velocity_mps()[1];
    t.yaw_rad = m.yaw_rad();
    t.finished = m.finished();
    scene_.set_target(t);
  }
  void on(const msg::Proximity& m) {
    if (m.vehicle_id() != id_) return;
    BeamsView b;
    b.tick = m.tick();
    b.range_max_m = m.range_max_m();
    for (std::size_t i = 0; i < b.beams.size(); ++i) {
      const msg::Beam& in = m.beams()[i];
      b.beams[i].hit = in.hit();
      b.beams[i].range_m = in.range_m();
      b.beams[i].origin_m = xy(in.origin_m());
      b.beams[i].end_m = xy(in.hit_point_m());
    }
    scene_.set_beams(b);
  }
  void on(const msg::AvoidanceCommand& m) {
    if (m.vehicle_id() != id_) return;
    AvoidanceView a;
    a.tick = m.tick();
    a.force = m.force();
    a.repulsive = m.repulsive();
    a.vortex = m.vortex();
    a.blend_weight = m.blend_weight();
    a.avoid_mode = m.avoid_mode();
    a.obstacle_found = m.obstacle_found();
    a.closest_distance_m = m.closest_distance_m();
    scene_.set_avoidance(a);
  }
  void on(const msg::ControlDebug& m) {
    if (m.vehicle_id() == id_) scene_.set_setpoint(m.setpoint_m());
  }
  void on(const msg::ControlStatus& m) {
    if (m.vehicle_id() == id_) scene_.set_stage(m.stage().to_string(), m.reason().to_string());
  }
  void on(const msg::OctomapMsg& m) {
    if (m.vehicle_id() != id_) return;
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      map_bytes_ = m.data();
    }
    wake();
  }
  void on(const msg::TargetPath& m) {
    if (m.vehicle_id() != id_) return;
    scene_.set_path(m.planner().to_string(), m.x_m(), m.y_m());
  }

  const std::uint32_t id_;
  // Before the DDS entities: the listeners use them as soon as the readers exist.
  Scene scene_;
  std::mutex rtf_mutex_;
  RealTimeFactor rtf_;
  std::mutex map_mutex_;
  std::optional<std::vector<std::uint8_t>> map_bytes_;
  std::mutex wake_mutex_;
  std::condition_variable wake_;
  bool woken_ = false;
  std::uint16_t port_;
  std::optional<Server> server_;
  template <typename Msg>
  service::Input<Msg>& view() {
    return input<Msg>([this](const Msg& m) { on(m); });
  }
  service::Input<msg::SimClock>& clock_ = view<msg::SimClock>();
  service::Input<msg::VehicleState>& state_ = view<msg::VehicleState>();
  service::Input<msg::TargetState>& target_ = view<msg::TargetState>();
  service::Input<msg::Proximity>& proximity_ = view<msg::Proximity>();
  service::Input<msg::AvoidanceCommand>& avoidance_ = view<msg::AvoidanceCommand>();
  service::Input<msg::ControlDebug>& debug_ = view<msg::ControlDebug>();
  service::Input<msg::ControlStatus>& status_ = view<msg::ControlStatus>();
  service::Input<msg::OctomapMsg>& octomap_ = view<msg::OctomapMsg>();
  service::Input<msg::TargetPath>& path_ = view<msg::TargetPath>();
};

}  // namespace
}  // namespace uav::viewer

int main(int argc, char** argv) {
  std::uint16_t port = uav::viewer::kDefaultPort;
  const auto extra = [&port](int& i, int argc, char** argv) {
    if (std::string(argv[i]) != "--port") return false;
    if (i + 1 >= argc) {
      std::cerr << argv[0] << ": --port needs a value\n";
      std::exit(2);
    }
    const std::string v = argv[++i];
    char* end = nullptr;
    const long p = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || p < 0 || p > 65535) {
      std::cerr << argv[0] << ": --port " << v << " is not a port in [0, 65535]\n";
      std::exit(2);
    }
    port = static_cast<std::uint16_t>(p);
    return true;
  };
  return uav::service::main(
      argc, argv, uav::viewer::kAbout,
      [&port](const uav::ServiceOptions& o) {
        return std::make_unique<uav::viewer::ViewerService>(o, port);
      },
      extra, uav::viewer::kPortHelp);
}
