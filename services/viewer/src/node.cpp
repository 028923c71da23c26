// uav_viewer: the live view, a local web page drawing the run from above as it goes, and a
// Foxglove WebSocket server carrying every topic of the run and a 3D scene.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>
#include <type_traits>
#include <uav_msgs/idl_text.hpp>
#include <vector>

#include "foxglove_scene.hpp"
#include "foxglove_server.hpp"
#include "uav/paths.hpp"
#include "uav/service.hpp"
#include "uav/world.hpp"
#include "viewer.hpp"

namespace uav::viewer {
namespace {

constexpr std::uint16_t kDefaultPort = 8765;
// Foxglove's own default is 8765, which the page had first.
constexpr std::uint16_t kDefaultFoxglovePort = 8766;

const char* kAbout =
    "uav_viewer: the live view, a local web page drawing the run from above as it goes, and a\n"
    "Foxglove WebSocket server. Writes nothing on DDS; serves on 127.0.0.1 only by default:\n"
    "  http://127.0.0.1:PORT/       the page (a 2D top view)\n"
    "  ws://127.0.0.1:PORT/ws       the scene as JSON, at most 20 pushes per second\n"
    "  http://127.0.0.1:PORT/state  the current scene as JSON, once\n"
    "  ws://127.0.0.1:FOXPORT       Foxglove WebSocket (foxglove.websocket.v1): in Foxglove, Open\n"
    "                               connection, Foxglove WebSocket, this URL. Every topic of the\n"
    "                               run as CDR (omgidl schemas of idl/uav_msgs.idl, log time =\n"
    "                               simulation time, every sample), viewer/scene (a\n"
    "                               foxglove.SceneUpdate: vehicle, person, obstacles, beams,\n"
    "                               setpoint, path; at most 20 per second) and viewer/tf\n"
    "                               (foxglove.FrameTransform world -> vehicle); the server's time\n"
    "                               is the simulation clock\n"
    "Not a role of the scenario: it announces nothing and answers no readiness nor tick, and its\n"
    "readers are best effort (QoS profile 'view'; reliable only on the latched topics and\n"
    "sim/hello, whose writers keep their samples for late joiners anyway), so no writer ever\n"
    "waits for it; its process still takes CPU (on 2 cores a lockstep run of scenario 3 went\n"
    "10 to 25 % slower beside it). Prints 'viewer: http://127.0.0.1:PORT/' then\n"
    "'foxglove: ws://127.0.0.1:FOXPORT' once listening. Waits for data when started before a\n"
    "run; exits after the end-of-run marker (final state pushed) or on SIGINT/SIGTERM.\n";
const char* kPortHelp =
    "  --port N         HTTP and WebSocket port of the page on 127.0.0.1 (default 8765; 0: a\n"
    "                   free one)\n"
    "  --foxglove-port N|off\n"
    "                   the Foxglove WebSocket port (default 8766; 0: a free one; off: none)\n"
    "  --foxglove-address A\n"
    "                   the address it listens on (default 127.0.0.1; e.g. 0.0.0.0 to let other\n"
    "                   machines connect: anyone who reaches it then reads the whole run)\n"
    "  --allow-origin ORIGIN\n"
    "                   also serve pages of ORIGIN (scheme://host[:port], e.g.\n"
    "                   https://app.foxglove.dev), on both servers; repeatable. A browser\n"
    "                   names the page that opens a WebSocket in its Origin header: by default\n"
    "                   only pages of this machine's loopback (http(s)://127.0.0.1, localhost,\n"
    "                   [::1], any port) and clients that send none (not browsers) are served,\n"
    "                   others get HTTP 403, so a web page of any site cannot read the run\n"
    "Limits (per server; a client cannot knock the viewer over nor bloat it):\n"
    "  a client message larger than 64 KiB closes its connection (1009, message too big);\n"
    "  JSON nested deeper than 64 levels is refused unread (a Foxglove status error);\n"
    "  at most 16 WebSocket connections at once (the next handshake: HTTP 503);\n"
    "  at most 1024 subscriptions per Foxglove connection (the rest: a status error);\n"
    "  a client that reads slower than the run writes has a queue of at most 4096 messages and\n"
    "  4 MiB (the page) or 16 MiB (Foxglove; one payload held once for every client): past that\n"
    "  its oldest messages are dropped (Foxglove: counted in a status warning, at most every\n"
    "  5 s); its socket is handed 1 MiB at a time. Memory goes back when a client leaves.\n";

// The help above names the limits: it must follow them.
static_assert(kMaxMessageBytes == 64 * 1024 && kMaxJsonDepth == 64 && kMaxClients == 16 &&
                  kMaxSubscriptions == 1024 && kMaxQueuedMessages == 4096 &&
                  kPageQueueBytes == 4u << 20 && kFoxgloveQueueBytes == 16u << 20 &&
                  kSocketWatermark == 1u << 20,
              "the limits changed: update kPortHelp");

struct Options {
  std::uint16_t port = kDefaultPort;
  std::optional<std::uint16_t> foxglove_port = kDefaultFoxglovePort;
  std::string foxglove_address = "127.0.0.1";
  std::vector<std::string> allowed_origins;
};

// Cells of a map-file world drawn at most: a large map as cubes would be megabytes of JSON.
constexpr std::size_t kMaxMapCubes = 20000;

// The host part of a ws:// URL that reaches `address` from this machine.
std::string url_host(const std::string& address) {
  if (address == "0.0.0.0") return "127.0.0.1";
  if (address == "::") return "[::1]";
  if (address.find(':') != std::string::npos) return "[" + address + "]";
  return address;
}

// The scenario's obstacles as the 3D view draws them, as world.cpp rasterises them.
std::vector<foxglove::Solid> solids(const WorldConfig& world) {
  std::vector<foxglove::Solid> out;
  for (const Obstacle& o : world.obstacles) {
    foxglove::Solid s;
    switch (o.kind) {
      case Obstacle::Kind::kBox:
        s.kind = "box";
        s.centre_m = o.center_m;
        s.size_m = o.size_m;
        s.yaw_rad = o.yaw_rad;
        break;
      case Obstacle::Kind::kCylinder:
        s.kind = "cylinder";
        s.shape = foxglove::Solid::Shape::kCylinder;
        s.centre_m = {o.base_m[0], o.base_m[1], 0.5 * o.height_m};
        s.size_m = {2.0 * o.radius_m, 2.0 * o.radius_m, o.height_m};
        break;
      case Obstacle::Kind::kWall: {
        // A box standing on the ground along the segment, flat-ended at from and to.
        const double dx = o.to_m[0] - o.from_m[0], dy = o.to_m[1] - o.from_m[1];
        s.kind = "wall";
        s.centre_m = {o.from_m[0] + 0.5 * dx, o.from_m[1] + 0.5 * dy, 0.5 * o.height_m};
        s.size_m = {std::hypot(dx, dy), o.thickness_m, o.height_m};
        s.yaw_rad = std::atan2(dy, dx);
        break;
      }
    }
    out.push_back(s);
  }
  return out;
}

// The simulation time a sample belongs to, for its log time: its own time, else that of its
// tick, else (a hello) none.
template <typename T, typename = void>
struct HasTime : std::false_type {};
template <typename T>
struct HasTime<T, std::void_t<decltype(std::declval<const T&>().time_s())>> : std::true_type {};
template <typename T, typename = void>
struct HasTick : std::false_type {};
template <typename T>
struct HasTick<T, std::void_t<decltype(std::declval<const T&>().tick())>> : std::true_type {};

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

class ViewerService final : public service::Service {
 public:
  ViewerService(const ServiceOptions& o, Options options)
      : Service("viewer", o, service::Kind::kPassive, service::ReaderQos::kView),
        id_(o.scenario.run.vehicle_id),
        scene_(id_),
        opts_(std::move(options)),
        obstacles_(solids(o.scenario.world)),
        look_{o.scenario.vehicle.arm_length_m, o.scenario.vehicle.radius_m} {}

 private:
  void before_open() override {
    Limits page;
    page.allowed_origins = opts_.allowed_origins;
    server_.emplace(
        read_page(), opts_.port, [this] { return scene_.snapshot_json(); }, page);
    if (!opts_.foxglove_port) return;
    // Every topic of the table the run writes (Scenario::writes_topic: what is advertised is
    // sent), under the recorder's MCAP schemas (so a Foxglove layout made on a run.mcap works
    // live too), then the viewer's own. Not the lockstep answers (sim/ack/ROLE): the protocol's,
    // not the flight's, answered once before tick 0 in realtime, often before a passive viewer
    // has matched their writer (run.mcap has them all).
    std::vector<foxglove::Channel> channels;
    for (const table::TopicRow& row : table::topics()) {
      if (!scenario().writes_topic(row.name) || row.type == table::kAckType) continue;
      // sim/events is kept for late joiners too, the newest event of each kind (the start, the
      // end, the newest crash, ...), as the latched topics keep their newest sample.
      channels.push_back({std::string(row.name), "cdr", std::string(row.type), msg::kIdlText,
                          "omgidl", row.latched || row.name == Topic<msg::SimEvent>::kName});
    }
    channels.push_back({"viewer/scene", "json", "foxglove.SceneUpdate",
                        foxglove::scene_update_schema(), "jsonschema", true});
    channels.push_back({"viewer/tf", "json", "foxglove.FrameTransform",
                        foxglove::frame_transform_schema(), "jsonschema", true});
    const Scenario& s = scenario();
    Limits fox_limits = foxglove::default_limits();
    fox_limits.allowed_origins = opts_.allowed_origins;
    try {
      fox_.emplace(
          std::move(channels), opts_.foxglove_address, *opts_.foxglove_port, "uav_viewer",
          std::map<std::string, std::string>{{"scenario", s.run.name},
                                             {"run_id", options().run_id},
                                             {"vehicle_id", std::to_string(id_)},
                                             {"mode", lockstep() ? "lockstep" : "realtime"}},
          fox_limits);
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string("Foxglove WebSocket server (--foxglove-port, "
                                           "--foxglove-address): ") +
                               e.what());
    }
    for (const foxglove::Channel& c : fox_->channels())
      fox_ids_[c.topic] = *fox_->channel_id(c.topic);
    scene_channel_ = fox_ids_.at("viewer/scene");
    tf_channel_ = fox_ids_.at("viewer/tf");
  }

  int loop() override {
    Server& server = *server_;
    std::cout << "viewer: http://127.0.0.1:" << server.port() << "/" << std::endl;
    if (fox_) {
      std::cout << "foxglove: ws://" << url_host(opts_.foxglove_address) << ":" << fox_->port()
                << std::endl;
      // The scenario's obstacles are known before any data: a client that connects now sees them.
      publish_foxglove(true);
    }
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
        // The obstacles and the path go out again only when they changed. A slow page keeps the
        // newest of each kind only.
        if (statics != pushed_static) {
          server.broadcast(scene_.snapshot_json(), "snapshot");
        } else {
          server.broadcast(scene_.state_json(), "state");
        }
        if (fox_) publish_foxglove(statics != pushed_static);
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
    if (fox_) {
      fox_->stop();
      if (const std::uint64_t n = fox_->skipped()) {
        std::cerr << "uav_viewer: Foxglove: skipped " << n
                  << " message(s) for connections that read slower than the run wrote" << std::endl;
      }
    }
    return 0;
  }

 private:
  // The server's time, the world when it changed, the moving scene and the vehicle's frame, all
  // stamped with the simulation time.
  void publish_foxglove(bool world) {
    const Scene::State s = scene_.state();
    const std::uint64_t now_ns = foxglove::time_ns(s.sim_time_s);
    fox_->publish_time(now_ns);
    if (world) {
      fox_->publish(
          scene_channel_, now_ns,
          foxglove::world_update_json(obstacles_, map_cells_, *scene_.path(), s.sim_time_s),
          "world");
    }
    fox_->publish(scene_channel_, now_ns, foxglove::scene_update_json(s, look_), "moving");
    if (s.vehicle) {
      fox_->publish(tf_channel_, foxglove::time_ns(s.vehicle->time_s),
                    foxglove::frame_transform_json(s));
    }
  }

  // A sample to the Foxglove channel of its topic, as CDR with its encapsulation header (as DDS
  // sent it and run.mcap keeps it). Serialised only when a client takes it, or to keep it for
  // later ones on a latched channel.
  template <typename Msg>
  void forward(const Msg& m, const std::string& topic = Topic<Msg>::kName,
               const std::string& latch_key = {}) {
    if (!fox_) return;
    const auto it = fox_ids_.find(topic);
    if (it == fox_ids_.end()) return;
    if (!fox_->wanted(it->second) && !fox_->channels()[it->second - 1].latched) return;
    static typename Topic<Msg>::PubSub type;  // serialize() keeps no state: shared by listeners
    Msg copy = m;                             // serialize() takes a non-const pointer
    eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
    if (!type.serialize(&copy, &payload)) {
      std::cerr << "uav_viewer: a sample of " << topic << " does not serialise; not forwarded"
                << std::endl;
      return;
    }
    double t = now_s_.load();
    if constexpr (HasTime<Msg>::value) {
      t = m.time_s();
    } else if constexpr (HasTick<Msg>::value) {
      t = static_cast<double>(m.tick()) * scenario().run.dt();
    }
    fox_->publish(it->second, foxglove::time_ns(t),
                  std::string(reinterpret_cast<const char*>(payload.data), payload.length),
                  latch_key);
  }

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
      const auto map = world::from_bytes(bytes);
      // A world given as a map file has no primitives: the 3D view draws its cells.
      if (fox_ && obstacles_.empty()) map_cells_ = cubes(*map);
      scene_.set_obstacles(footprint(*map));
    } catch (const std::exception& e) {
      std::cerr << "uav_viewer: world/octomap not drawn: " << e.what() << std::endl;
    }
  }

  std::vector<foxglove::Solid> cubes(const octomap::OcTree& map) {
    std::vector<foxglove::Solid> out;
    std::size_t occupied = 0;
    for (auto it = map.begin_leafs(), end = map.end_leafs(); it != end; ++it) {
      if (!map.isNodeOccupied(*it)) continue;
      if (++occupied > kMaxMapCubes) continue;
      const double e = it.getSize();
      out.push_back({foxglove::Solid::Shape::kBox,
                     {it.getX(), it.getY(), it.getZ()},
                     {e, e, e},
                     0.0,
                     "cell"});
    }
    if (occupied > kMaxMapCubes) {
      std::cerr << "uav_viewer: the map has " << occupied << " occupied cells; the 3D view draws "
                << kMaxMapCubes << " of them" << std::endl;
    }
    return out;
  }

  void on(const msg::SimClock& m) {
    forward(m);
    now_s_ = m.time_s();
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
    forward(m);
    if (m.vehicle_id() != id_) return;
    VehicleView v;
    v.tick = m.tick();
    v.time_s = m.time_s();
    v.position_m = m.position_m();
    v.velocity_mps = m.velocity_mps();
    v.roll_rad = m.euler_rad()[0];
    v.pitch_rad = m.euler_rad()[1];
    v.yaw_rad = m.euler_rad()[2];
    v.motors_cut = m.motors_cut();
    scene_.set_vehicle(v);
  }
  void on(const msg::TargetState& m) {
    forward(m);
    if (m.vehicle_id() != id_) return;
    TargetView t;
    t.tick = m.tick();
    t.time_s = m.time_s();
    t.x_m = m.position_m()[0];
    t.y_m = m.position_m()[1];
    t.z_m = m.position_m()[2];
    t.vx_mps = m.velocity_mps()[0];
    t.vy_mps = m.velocity_mps()[1];
    t.yaw_rad = m.yaw_rad();
    t.finished = m.finished();
    scene_.set_target(t);
  }
  void on(const msg::Proximity& m) {
    forward(m);
    if (m.vehicle_id() != id_) return;
    BeamsView b;
    b.tick = m.tick();
    b.time_s = m.time_s();
    b.range_max_m = m.range_max_m();
    for (std::size_t i = 0; i < b.beams.size(); ++i) {
      const msg::Beam& in = m.beams()[i];
      b.beams[i].hit = in.hit();
      b.beams[i].range_m = in.range_m();
      b.beams[i].origin_m = in.origin_m();
      b.beams[i].end_m = in.hit_point_m();
    }
    scene_.set_beams(b);
  }
  void on(const msg::AvoidanceCommand& m) {
    forward(m);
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
    forward(m);
    if (m.vehicle_id() == id_) scene_.set_setpoint(m.setpoint_m());
  }
  void on(const msg::ControlStatus& m) {
    forward(m);
    if (m.vehicle_id() == id_) scene_.set_stage(m.stage().to_string(), m.reason().to_string());
  }
  void on(const msg::OctomapMsg& m) {
    forward(m);
    if (m.vehicle_id() != id_) return;
    {
      std::lock_guard<std::mutex> lock(map_mutex_);
      map_bytes_ = m.data();
    }
    wake();
  }
  void on(const msg::TargetPath& m) {
    forward(m);
    if (m.vehicle_id() != id_) return;
    scene_.set_path(m.planner().to_string(), m.x_m(), m.y_m());
  }
  // Kept for late joiners by kind (the channel is latched).
  void on(const msg::SimEvent& m) {
    forward(m, Topic<msg::SimEvent>::kName,
            m.kind().to_string() + "/" + std::to_string(m.vehicle_id()));
  }
  // The topics read for Foxglove only (the page draws none of them): forwarded as they come.
  template <typename Msg>
  void on(const Msg& m) {
    forward(m);
  }
  // Latched per service, as sim/hello keeps each service's newest hello for late joiners.
  void on(const msg::ServiceHello& m) {
    forward(m, Topic<msg::ServiceHello>::kName, m.service().to_string());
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
  const Options opts_;
  // Set before the DDS entities exist, read-only after: the listeners read them unlocked.
  const std::vector<foxglove::Solid> obstacles_;
  const foxglove::VehicleLook look_;
  std::optional<Server> server_;
  std::optional<foxglove::Server> fox_;
  std::map<std::string, std::uint32_t> fox_ids_;  // topic -> channel id
  std::uint32_t scene_channel_ = 0, tf_channel_ = 0;
  std::vector<foxglove::Solid> map_cells_;  // the push thread's alone
  std::atomic<double> now_s_{0.0};          // the newest sim/clock time
  template <typename Msg>
  service::Input<Msg>& view(std::string note = {}) {
    return input<Msg>([this](const Msg& m) { on(m); }, std::move(note));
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
  service::Input<msg::SimEnd>& end_ = view<msg::SimEnd>("for Foxglove");
  service::Input<msg::SimEvent>& events_ = view<msg::SimEvent>("for Foxglove");
  service::Input<msg::MotorCommand>& motors_ = view<msg::MotorCommand>("for Foxglove");
  service::Input<msg::ImuSample>& imu_ = view<msg::ImuSample>("for Foxglove");
  service::Input<msg::PositionFix>& fixes_ = view<msg::PositionFix>("for Foxglove");
  service::Input<msg::AltimeterSample>& altimeter_ = view<msg::AltimeterSample>("for Foxglove");
  service::Input<msg::WindState>& wind_ = view<msg::WindState>("for Foxglove");
  service::Input<msg::VehicleEstimate>& estimate_ = view<msg::VehicleEstimate>("for Foxglove");
  service::Input<msg::TargetDetections>& detections_ =
      view<msg::TargetDetections>("for Foxglove");
  service::Input<msg::TargetTrack>& track_ = view<msg::TargetTrack>("for Foxglove");
  service::Input<msg::WalkerStates>& walkers_ = view<msg::WalkerStates>("for Foxglove");
  service::Input<msg::ServiceHello>& hello_ = view<msg::ServiceHello>("for Foxglove");
};

}  // namespace
}  // namespace uav::viewer

int main(int argc, char** argv) {
  uav::viewer::Options options;
  const auto value = [](int& i, int argc, char** argv) {
    if (i + 1 >= argc) {
      std::cerr << argv[0] << ": " << argv[i] << " needs a value\n";
      std::exit(2);
    }
    return std::string(argv[++i]);
  };
  const auto port = [](const char* exe, const std::string& option, const std::string& v) {
    char* end = nullptr;
    const long p = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || p < 0 || p > 65535) {
      std::cerr << exe << ": " << option << " " << v << " is not a port in [0, 65535]\n";
      std::exit(2);
    }
    return static_cast<std::uint16_t>(p);
  };
  const auto extra = [&](int& i, int argc, char** argv) {
    const std::string option = argv[i];
    if (option == "--port") {
      options.port = port(argv[0], option, value(i, argc, argv));
    } else if (option == "--foxglove-port") {
      const std::string v = value(i, argc, argv);
      options.foxglove_port.reset();
      if (v != "off") options.foxglove_port = port(argv[0], option, v);
    } else if (option == "--foxglove-address") {
      options.foxglove_address = value(i, argc, argv);
      if (options.foxglove_address.empty()) {
        std::cerr << argv[0] << ": --foxglove-address needs an IPv4 or IPv6 address\n";
        std::exit(2);
      }
    } else if (option == "--allow-origin") {
      std::string v = value(i, argc, argv);
      while (!v.empty() && v.back() == '/') v.pop_back();
      if (v.find("://") == std::string::npos ||
          v.find('/', v.find("://") + 3) != std::string::npos) {
        std::cerr << argv[0] << ": --allow-origin " << v
                  << " is not an origin: scheme://host[:port], no path\n";
        std::exit(2);
      }
      options.allowed_origins.push_back(v);
    } else {
      return false;
    }
    return true;
  };
  return uav::service::main(
      argc, argv, uav::viewer::kAbout,
      [&options](const uav::ServiceOptions& o) {
        return std::make_unique<uav::viewer::ViewerService>(o, options);
      },
      extra, uav::viewer::kPortHelp);
}
