#include "viewer.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <future>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <thread>
#include <tuple>
#include <utility>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "ws_listen.hpp"

namespace uav::viewer {

using nlohmann::json;

namespace {

// Coordinates sent to the page are rounded to 0.1 mm: far below a pixel, and the obstacle list
// (thousands of cells) stays compact.
double round4(double v) { return std::round(v * 1e4) / 1e4; }

long long key4(double v) { return std::llround(v * 1e4); }

const char* const kBeamNames[8] = {"N", "S", "E", "W", "NE", "NW", "SE", "SW"};

}  // namespace

void Scene::set_vehicle(const VehicleView& v) {
  std::lock_guard<std::mutex> lock(mutex_);
  dynamic_.vehicle = v;
  ++dynamic_.version;
}

void Scene::set_target(const TargetView& t) {
  std::lock_guard<std::mutex> lock(mutex_);
  dynamic_.target = t;
  ++dynamic_.version;
}

void Scene::set_beams(const BeamsView& b) {
  std::lock_guard<std::mutex> lock(mutex_);
  dynamic_.beams = b;
  ++dynamic_.version;
}

void Scene::set_avoidance(const AvoidanceView& a) {
  std::lock_guard<std::mutex> lock(mutex_);
  dynamic_.avoidance = a;
  ++dynamic_.version;
}

void Scene::set_setpoint(const std::array<double, 3>& p) {
  std::lock_guard<std::mutex> lock(mutex_);
  dynamic_.setpoint = p;
  ++dynamic_.version;
}

void Scene::set_stage(const std::string& stage, const std::string& reason) {
  std::lock_guard<std::mutex> lock(mutex_);
  dynamic_.stage = std::make_pair(stage, reason);
  ++dynamic_.version;
}

void Scene::set_obstacles(const std::vector<Cell>& cells) {
  // An OcTree leaf of edge s sits on a grid of pitch s from the origin, so the cell that could
  // cover a smaller one has its centre at (floor(x / s) + 0.5) * s. Larger cells go first; a
  // cell whose column is already covered by a kept larger (or equal) cell adds nothing seen
  // from above.
  std::vector<Cell> sorted(cells);
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const Cell& a, const Cell& b) { return a.size_m > b.size_m; });
  std::map<long long, std::set<std::pair<long long, long long>>> kept_by_size;
  auto kept = std::make_shared<std::vector<Cell>>();
  kept->reserve(sorted.size());
  for (const Cell& c : sorted) {
    if (!(c.size_m > 0.0) || !std::isfinite(c.x_m) || !std::isfinite(c.y_m)) continue;
    bool covered = false;
    for (const auto& [size_key, centres] : kept_by_size) {
      const double s = static_cast<double>(size_key) * 1e-4;
      if (s < c.size_m - 1e-9) continue;
      const double cx = (std::floor(c.x_m / s) + 0.5) * s;
      const double cy = (std::floor(c.y_m / s) + 0.5) * s;
      if (centres.count({key4(cx), key4(cy)}) || centres.count({key4(c.x_m), key4(c.y_m)})) {
        covered = true;
        break;
      }
    }
    if (covered) continue;
    kept_by_size[key4(c.size_m)].emplace(key4(c.x_m), key4(c.y_m));
    kept->push_back({round4(c.x_m), round4(c.y_m), round4(c.size_m)});
  }
  std::lock_guard<std::mutex> lock(mutex_);
  obstacles_ = std::move(kept);
  ++dynamic_.version;
  ++dynamic_.static_version;
}

void Scene::set_path(const std::string& planner, const std::vector<double>& x_m,
                     const std::vector<double>& y_m) {
  const std::size_t n = std::min(x_m.size(), y_m.size());
  auto path = std::make_shared<Path>();
  path->planner = planner;
  path->x_m.assign(x_m.begin(), x_m.begin() + static_cast<std::ptrdiff_t>(n));
  path->y_m.assign(y_m.begin(), y_m.begin() + static_cast<std::ptrdiff_t>(n));
  std::lock_guard<std::mutex> lock(mutex_);
  path_ = std::move(path);
  ++dynamic_.version;
  ++dynamic_.static_version;
}

void Scene::set_progress(std::int64_t tick, double sim_time_s, double real_time_factor) {
  std::lock_guard<std::mutex> lock(mutex_);
  dynamic_.tick = tick;
  dynamic_.sim_time_s = sim_time_s;
  if (std::isfinite(real_time_factor)) {
    dynamic_.rtf = real_time_factor;
  } else {
    dynamic_.rtf.reset();
  }
  ++dynamic_.version;
}

void Scene::set_ended() {
  std::lock_guard<std::mutex> lock(mutex_);
  dynamic_.ended = true;
  ++dynamic_.version;
}

std::uint64_t Scene::version() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dynamic_.version;
}

std::uint64_t Scene::static_version() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dynamic_.static_version;
}

bool Scene::ended() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dynamic_.ended;
}

Scene::State Scene::state() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return dynamic_;
}

std::shared_ptr<const Scene::Path> Scene::path() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return path_;
}

std::string Scene::snapshot_json() const { return json_text(true); }
std::string Scene::state_json() const { return json_text(false); }

std::string Scene::json_text(bool with_static) const {
  State d;
  std::shared_ptr<const std::vector<Cell>> obstacles;
  std::shared_ptr<const Path> path;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    d = dynamic_;
    obstacles = obstacles_;
    path = path_;
  }
  json j;
  j["type"] = with_static ? "snapshot" : "state";
  j["vehicle_id"] = vehicle_id_;
  j["tick"] = d.tick;
  j["sim_time_s"] = d.sim_time_s;
  j["rtf"] = d.rtf ? json(*d.rtf) : json(nullptr);
  j["ended"] = d.ended;
  j["static_version"] = d.static_version;
  if (d.vehicle) {
    const VehicleView& v = *d.vehicle;
    j["vehicle"] = {{"tick", v.tick},          {"time_s", v.time_s},
                    {"x", v.position_m[0]},    {"y", v.position_m[1]},
                    {"z", v.position_m[2]},    {"yaw", v.yaw_rad},
                    {"vx", v.velocity_mps[0]}, {"vy", v.velocity_mps[1]},
                    {"vz", v.velocity_mps[2]}, {"motors_cut", v.motors_cut}};
  } else {
    j["vehicle"] = nullptr;
  }
  if (d.target) {
    const TargetView& t = *d.target;
    j["target"] = {{"tick", t.tick}, {"time_s", t.time_s},    {"x", t.x_m},
                   {"y", t.y_m},     {"yaw", t.yaw_rad},      {"vx", t.vx_mps},
                   {"vy", t.vy_mps}, {"finished", t.finished}};
  } else {
    j["target"] = nullptr;
  }
  // Horizontal, as the follow distance and the metrics are.
  j["distance_m"] = (d.vehicle && d.target)
                        ? json(std::hypot(d.vehicle->position_m[0] - d.target->x_m,
                                          d.vehicle->position_m[1] - d.target->y_m))
                        : json(nullptr);
  if (d.beams) {
    json list = json::array();
    for (std::size_t i = 0; i < d.beams->beams.size(); ++i) {
      const BeamView& b = d.beams->beams[i];
      list.push_back({{"name", kBeamNames[i]},
                      {"hit", b.hit},
                      {"range_m", b.range_m},
                      {"x0", b.origin_m[0]},
                      {"y0", b.origin_m[1]},
                      {"x1", b.end_m[0]},
                      {"y1", b.end_m[1]}});
    }
    j["beams"] = {{"tick", d.beams->tick}, {"range_max_m", d.beams->range_max_m}, {"list", list}};
  } else {
    j["beams"] = nullptr;
  }
  if (d.avoidance) {
    const AvoidanceView& a = *d.avoidance;
    j["avoidance"] = {
        {"tick", a.tick},
        {"fx", a.force[0]},
        {"fy", a.force[1]},
        {"rep_x", a.repulsive[0]},
        {"rep_y", a.repulsive[1]},
        {"vor_x", a.vortex[0]},
        {"vor_y", a.vortex[1]},
        {"w", a.blend_weight},
        {"avoid_mode", a.avoid_mode},
        {"obstacle_found", a.obstacle_found},
        {"closest_m", a.closest_distance_m < 0.0 ? json(nullptr) : json(a.closest_distance_m)}};
  } else {
    j["avoidance"] = nullptr;
  }
  j["setpoint"] =
      d.setpoint ? json{{"x", (*d.setpoint)[0]}, {"y", (*d.setpoint)[1]}, {"z", (*d.setpoint)[2]}}
                 : json(nullptr);
  j["stage"] =
      d.stage ? json{{"name", d.stage->first}, {"reason", d.stage->second}} : json(nullptr);
  if (with_static) {
    json cells = json::array();
    for (const Cell& c : *obstacles) cells.push_back({c.x_m, c.y_m, c.size_m});
    j["obstacles"] = std::move(cells);
    json px = json::array(), py = json::array();
    for (double v : path->x_m) px.push_back(round4(v));
    for (double v : path->y_m) py.push_back(round4(v));
    j["path"] = {{"planner", path->planner}, {"x", std::move(px)}, {"y", std::move(py)}};
  }
  // Replace rather than throw on a stray invalid UTF-8 byte in a free-text field.
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

bool Throttle::allow(Clock::time_point now) {
  if (last_ && now - *last_ < period_) return false;
  last_ = now;
  return true;
}

void RealTimeFactor::observe(double sim_time_s, Clock::time_point wall) {
  if (!std::isfinite(sim_time_s)) return;
  // A new run (the clock went backwards) starts a new estimate.
  if (!samples_.empty() && sim_time_s < samples_.back().sim_s) samples_.clear();
  // Keep one sample per 10 ms at most (a lockstep run ticks thousands of times a second), but
  // always the newest one.
  if (samples_.size() >= 2 &&
      wall - samples_[samples_.size() - 2].wall < std::chrono::milliseconds(10)) {
    samples_.back() = {wall, sim_time_s};
  } else {
    samples_.push_back({wall, sim_time_s});
  }
  // Drop what left the window, keeping the newest sample at or before its start.
  std::size_t drop = 0;
  while (drop + 1 < samples_.size() && samples_[drop + 1].wall <= wall - window_) ++drop;
  if (drop > 0)
    samples_.erase(samples_.begin(), samples_.begin() + static_cast<std::ptrdiff_t>(drop));
}

std::optional<double> RealTimeFactor::value() const {
  if (samples_.size() < 2) return std::nullopt;
  const double wall_s =
      std::chrono::duration<double>(samples_.back().wall - samples_.front().wall).count();
  if (wall_s < 0.1) return std::nullopt;
  return (samples_.back().sim_s - samples_.front().sim_s) / wall_s;
}

// ---------------------------------------------------------------------------------------------
// Server

namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;

}  // namespace

std::string host_name(const std::string& host_header) {
  std::string host = host_header;
  if (!host.empty() && host.front() == '[') {
    host = host.substr(0, host.find(']') + 1);
  } else if (std::count(host.begin(), host.end(), ':') <= 1) {
    host = host.substr(0, host.find(':'));
  }
  std::transform(host.begin(), host.end(), host.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return host;
}

// Only names of this machine's loopback are served: a page elsewhere that resolves its own
// name to 127.0.0.1 (DNS rebinding) is refused.
bool loopback_host(const std::string& host_header) {
  const std::string host = host_name(host_header);
  return host == "127.0.0.1" || host == "localhost" || host == "[::1]";
}

struct Server::Impl {
  explicit Impl(Limits l) : limits(std::move(l)) {}
  WsServer ws;
  const Limits limits;
  std::string html;
  std::function<std::string()> on_open;
  // Touched only on the I/O thread. Admitted: handshakes accepted (open or opening).
  std::set<Hdl, std::owner_less<Hdl>> admitted;
  std::map<Hdl, SendQueue, std::owner_less<Hdl>> connections;
  std::optional<QueuePump<WsServer>> pump;
  std::atomic<std::size_t> count{0};
  std::thread thread;
  std::future<void> done;
  std::mutex stop_mutex;
  bool stopped = false;

  void enqueue(const Hdl& hdl, SendQueue& queue, std::shared_ptr<const std::string> message,
               std::string key) {
    SendQueue::Message m;
    m.body = std::move(message);
    m.key = std::move(key);
    queue.push(std::move(m));
    pump->drain(hdl, queue);
  }
};

Server::Server(std::string index_html, std::uint16_t port, std::function<std::string()> on_open,
               Limits limits)
    : impl_(std::make_unique<Impl>(std::move(limits))) {
  Impl& d = *impl_;
  d.html = std::move(index_html);
  d.on_open = std::move(on_open);
  d.ws.clear_access_channels(websocketpp::log::alevel::all);
  d.ws.clear_error_channels(websocketpp::log::elevel::all);
  d.ws.init_asio();
  d.ws.set_reuse_addr(true);
  // The page sends nothing: anything large closes its connection (1009), as a large HTTP body
  // is refused (413).
  d.ws.set_max_message_size(d.limits.max_message_bytes);
  d.ws.set_max_http_body_size(d.limits.max_message_bytes);
  d.pump.emplace(d.ws, d.limits.socket_watermark, [&d] {
    for (auto& [hdl, queue] : d.connections) d.pump->drain(hdl, queue);
  });

  d.ws.set_http_handler([&d](Hdl hdl) {
    WsServer::connection_ptr con = d.ws.get_con_from_hdl(hdl);
    if (!loopback_host(con->get_request_header("Host"))) {
      con->set_status(websocketpp::http::status_code::forbidden);
      con->set_body("loopback only\n");
      return;
    }
    if (!origin_allowed(con->get_request_header("Origin"), d.limits.allowed_origins)) {
      refuse_origin(*con);
      return;
    }
    const std::string resource = con->get_resource();
    const std::string path = resource.substr(0, resource.find('?'));
    con->append_header("Cache-Control", "no-store");
    if (path == "/" || path == "/index.html") {
      con->set_status(websocketpp::http::status_code::ok);
      con->append_header("Content-Type", "text/html; charset=utf-8");
      con->set_body(d.html);
    } else if (path == "/state") {
      // The same snapshot a new WebSocket client gets: handy from a shell.
      con->set_status(websocketpp::http::status_code::ok);
      con->append_header("Content-Type", "application/json");
      con->set_body(d.on_open ? d.on_open() : "{}");
    } else {
      con->set_status(websocketpp::http::status_code::not_found);
      con->append_header("Content-Type", "text/plain");
      con->set_body("not found: " + path + "\n");
    }
  });
  d.ws.set_validate_handler([&d](Hdl hdl) {
    WsServer::connection_ptr con = d.ws.get_con_from_hdl(hdl);
    if (con->get_resource() != "/ws" || !loopback_host(con->get_request_header("Host"))) {
      return false;
    }
    if (!origin_allowed(con->get_request_header("Origin"), d.limits.allowed_origins)) {
      refuse_origin(*con);
      return false;
    }
    if (d.admitted.size() >= d.limits.max_clients) {
      refuse_full(*con, d.limits.max_clients);
      return false;
    }
    d.admitted.insert(hdl);
    return true;
  });
  d.ws.set_open_handler([&d](Hdl hdl) {
    SendQueue& queue =
        d.connections.emplace(hdl, SendQueue(d.limits.max_queue_bytes, d.limits.max_queue_messages))
            .first->second;
    d.count = d.connections.size();
    if (d.on_open) {
      d.enqueue(hdl, queue, std::make_shared<const std::string>(d.on_open()), "snapshot");
    }
  });
  const auto forget = [&d](Hdl hdl) {
    d.admitted.erase(hdl);
    if (d.connections.erase(hdl) == 0) return;
    d.count = d.connections.size();
    d.pump->release_memory_soon();
  };
  d.ws.set_close_handler(forget);
  d.ws.set_fail_handler(forget);

  port_ = listen_and_run(d.ws, websocketpp::lib::asio::ip::make_address("127.0.0.1"), port, d.done,
                         d.thread);
}

Server::~Server() { stop(); }

void Server::broadcast(std::string message, std::string key) {
  Impl& d = *impl_;
  auto shared = std::make_shared<const std::string>(std::move(message));
  websocketpp::lib::asio::post(d.ws.get_io_service(), [&d, shared, key = std::move(key)] {
    for (auto& [hdl, queue] : d.connections) d.enqueue(hdl, queue, shared, key);
  });
}

std::size_t Server::clients() const { return impl_->count.load(); }

void Server::stop() {
  Impl& d = *impl_;
  std::lock_guard<std::mutex> lock(d.stop_mutex);
  if (d.stopped) return;
  d.stopped = true;
  websocketpp::lib::asio::post(d.ws.get_io_service(), [&d] { d.pump->stop(); });
  close_and_join(
      d.ws,
      [&d](const auto& close) {
        for (const auto& entry : d.connections) close(entry.first);
      },
      d.done, d.thread);
}

}  // namespace uav::viewer
