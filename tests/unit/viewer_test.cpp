// The live view without DDS: the scene's JSON carries what the page draws, with the right values;
// the throttle and the real-time factor; the server serves the page and pushes over a WebSocket
// on loopback.
#include "viewer.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "loopback_client.hpp"

namespace uav::viewer {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

VehicleView vehicle(double x, double y, double yaw, std::int64_t tick) {
  VehicleView v;
  v.tick = tick;
  v.time_s = 0.01 * static_cast<double>(tick);
  v.position_m = {x, y, 1.5};
  v.velocity_mps = {0.8, 0.1, 0.0};
  v.yaw_rad = yaw;
  return v;
}

TEST(Scene, EmptySnapshotHasEveryFieldAsNull) {
  const Scene scene(3);
  const json j = json::parse(scene.snapshot_json());
  EXPECT_EQ(j["type"], "snapshot");
  EXPECT_EQ(j["vehicle_id"], 3);
  EXPECT_EQ(j["tick"], -1);
  EXPECT_EQ(j["ended"], false);
  for (const char* key :
       {"vehicle", "target", "distance_m", "beams", "avoidance", "setpoint", "stage", "rtf"}) {
    ASSERT_TRUE(j.contains(key)) << key;
    EXPECT_TRUE(j[key].is_null()) << key;
  }
  EXPECT_TRUE(j["obstacles"].is_array());
  EXPECT_TRUE(j["obstacles"].empty());
  EXPECT_TRUE(j["path"]["x"].empty());
}

TEST(Scene, VehicleTargetAndHorizontalDistance) {
  Scene scene;
  scene.set_vehicle(vehicle(1.0, 2.0, 0.25, 120));
  TargetView t;
  t.tick = 119;
  t.time_s = 1.19;
  t.x_m = 4.0;
  t.y_m = 6.0;
  t.yaw_rad = -0.5;
  t.vx_mps = 0.8;
  scene.set_target(t);
  scene.set_progress(121, 1.21, 0.98);
  const json j = json::parse(scene.state_json());
  EXPECT_EQ(j["type"], "state");
  EXPECT_EQ(j["tick"], 121);
  EXPECT_DOUBLE_EQ(j["sim_time_s"], 1.21);
  EXPECT_DOUBLE_EQ(j["rtf"], 0.98);
  EXPECT_EQ(j["vehicle"]["tick"], 120);
  EXPECT_DOUBLE_EQ(j["vehicle"]["time_s"], 1.2);
  EXPECT_DOUBLE_EQ(j["vehicle"]["x"], 1.0);
  EXPECT_DOUBLE_EQ(j["vehicle"]["y"], 2.0);
  EXPECT_DOUBLE_EQ(j["vehicle"]["z"], 1.5);
  EXPECT_DOUBLE_EQ(j["vehicle"]["yaw"], 0.25);
  EXPECT_DOUBLE_EQ(j["vehicle"]["vx"], 0.8);
  EXPECT_EQ(j["vehicle"]["motors_cut"], false);
  EXPECT_DOUBLE_EQ(j["target"]["x"], 4.0);
  EXPECT_DOUBLE_EQ(j["target"]["y"], 6.0);
  EXPECT_DOUBLE_EQ(j["target"]["yaw"], -0.5);
  EXPECT_EQ(j["target"]["finished"], false);
  // Horizontal only (the vehicle flies 1.5 m above the target): a 3-4-5 triangle.
  EXPECT_DOUBLE_EQ(j["distance_m"], 5.0);
}

TEST(Scene, StaticPartsOnlyInTheSnapshotAndVersioned) {
  Scene scene;
  const std::uint64_t v0 = scene.version();
  scene.set_vehicle(vehicle(0, 0, 0, 1));
  EXPECT_GT(scene.version(), v0);
  EXPECT_EQ(scene.static_version(), 0u);
  scene.set_path("sine", {0.0, 1.0, 2.0}, {0.0, 0.5, 0.0, 9.0});  // extra y ignored
  EXPECT_EQ(scene.static_version(), 1u);
  scene.set_obstacles({{4.025, 0.525, 0.05}});
  EXPECT_EQ(scene.static_version(), 2u);

  const json state = json::parse(scene.state_json());
  EXPECT_FALSE(state.contains("obstacles"));
  EXPECT_FALSE(state.contains("path"));
  EXPECT_EQ(state["static_version"], 2);

  const json snap = json::parse(scene.snapshot_json());
  EXPECT_EQ(snap["static_version"], 2);
  EXPECT_EQ(snap["path"]["planner"], "sine");
  EXPECT_EQ(snap["path"]["x"], json({0.0, 1.0, 2.0}));
  EXPECT_EQ(snap["path"]["y"], json({0.0, 0.5, 0.0}));
  ASSERT_EQ(snap["obstacles"].size(), 1u);
  EXPECT_DOUBLE_EQ(snap["obstacles"][0][0], 4.025);
  EXPECT_DOUBLE_EQ(snap["obstacles"][0][1], 0.525);
  EXPECT_DOUBLE_EQ(snap["obstacles"][0][2], 0.05);
}

TEST(Scene, ObstaclesSeenFromAboveAreDeduplicated) {
  Scene scene;
  const double r = 0.05;
  scene.set_obstacles({
      {1.025, 1.025, r},  // a column of three voxels at different heights ...
      {1.025, 1.025, r},
      {1.025, 1.025, r},
      {1.075, 1.025, r},    // ... its neighbour
      {1.05, 1.05, 2 * r},  // a pruned leaf of edge 0.1 covering both columns
      {2.025, 2.025, r},    // elsewhere, kept
      {3.0, 3.0, 0.0},      // degenerate, dropped
  });
  const json j = json::parse(scene.snapshot_json());
  ASSERT_EQ(j["obstacles"].size(), 2u) << j["obstacles"].dump();
  EXPECT_DOUBLE_EQ(j["obstacles"][0][2], 0.1);
  EXPECT_DOUBLE_EQ(j["obstacles"][1][0], 2.025);
}

TEST(Scene, BeamsAvoidanceSetpointStage) {
  Scene scene;
  BeamsView b;
  b.tick = 7;
  b.range_max_m = 2.0;
  for (std::size_t i = 0; i < 8; ++i) {
    b.beams[i].origin_m = {1.0, 1.0};
    b.beams[i].end_m = {1.0 + 2.0, 1.0};
    b.beams[i].range_m = 2.0;
  }
  b.beams[2].hit = true;
  b.beams[2].range_m = 0.7;
  b.beams[2].end_m = {1.0, 0.3};
  scene.set_beams(b);
  AvoidanceView a;
  a.tick = 6;
  a.force = {0.3, -0.4};
  a.repulsive = {0.1, 0.0};
  a.vortex = {0.2, -0.4};
  a.blend_weight = 0.75;
  a.avoid_mode = true;
  a.obstacle_found = true;
  a.closest_distance_m = -1.0;  // none: sent as null
  scene.set_avoidance(a);
  scene.set_setpoint({-1.2, 0.0, 1.5});
  scene.set_stage("follow", "target seen");
  const json j = json::parse(scene.state_json());
  EXPECT_EQ(j["beams"]["tick"], 7);
  EXPECT_DOUBLE_EQ(j["beams"]["range_max_m"], 2.0);
  ASSERT_EQ(j["beams"]["list"].size(), 8u);
  const char* names[] = {"N", "S", "E", "W", "NE", "NW", "SE", "SW"};
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_EQ(j["beams"]["list"][i]["name"], names[i]);
    EXPECT_EQ(j["beams"]["list"][i]["hit"], i == 2);
  }
  EXPECT_DOUBLE_EQ(j["beams"]["list"][2]["range_m"], 0.7);
  EXPECT_DOUBLE_EQ(j["beams"]["list"][2]["x1"], 1.0);
  EXPECT_DOUBLE_EQ(j["beams"]["list"][2]["y1"], 0.3);
  EXPECT_DOUBLE_EQ(j["beams"]["list"][0]["x0"], 1.0);
  EXPECT_DOUBLE_EQ(j["avoidance"]["fx"], 0.3);
  EXPECT_DOUBLE_EQ(j["avoidance"]["fy"], -0.4);
  EXPECT_DOUBLE_EQ(j["avoidance"]["vor_y"], -0.4);
  EXPECT_DOUBLE_EQ(j["avoidance"]["w"], 0.75);
  EXPECT_EQ(j["avoidance"]["avoid_mode"], true);
  EXPECT_TRUE(j["avoidance"]["closest_m"].is_null());
  EXPECT_DOUBLE_EQ(j["setpoint"]["x"], -1.2);
  EXPECT_EQ(j["stage"]["name"], "follow");
  EXPECT_EQ(j["stage"]["reason"], "target seen");
}

TEST(Scene, UnknownRateAndEndOfRun) {
  Scene scene;
  scene.set_progress(5, 0.05, std::nan(""));
  EXPECT_FALSE(scene.ended());
  scene.set_ended();
  EXPECT_TRUE(scene.ended());
  const json j = json::parse(scene.state_json());
  EXPECT_TRUE(j["rtf"].is_null());
  EXPECT_EQ(j["ended"], true);
}

TEST(Throttle, AtMostOnePushPerPeriod) {
  Throttle t(milliseconds(50));
  const Clock::time_point t0 = Clock::now();
  EXPECT_TRUE(t.allow(t0));
  EXPECT_EQ(t.next_allowed(), t0 + milliseconds(50));
  EXPECT_FALSE(t.allow(t0 + milliseconds(1)));
  EXPECT_FALSE(t.allow(t0 + milliseconds(49)));
  EXPECT_TRUE(t.allow(t0 + milliseconds(50)));
  // 1000 offers over one second: 20 pushes.
  Throttle u(milliseconds(50));
  int pushes = 0;
  for (int i = 0; i < 1000; ++i) pushes += u.allow(t0 + milliseconds(i)) ? 1 : 0;
  EXPECT_EQ(pushes, 20);
}

TEST(RealTimeFactor, SimSecondsPerWallSecondOverTheWindow) {
  RealTimeFactor rtf(std::chrono::seconds(2));
  const Clock::time_point t0 = Clock::now();
  rtf.observe(0.0, t0);
  EXPECT_FALSE(rtf.value().has_value());
  rtf.observe(0.1, t0 + milliseconds(50));
  EXPECT_FALSE(rtf.value().has_value()) << "too short to tell";
  // A lockstep run at 3x for 3 s (a sample every millisecond), then 1x for 3 s.
  for (int ms = 1; ms <= 3000; ++ms) rtf.observe(3e-3 * ms, t0 + milliseconds(ms));
  ASSERT_TRUE(rtf.value().has_value());
  EXPECT_NEAR(*rtf.value(), 3.0, 0.02);
  for (int ms = 1; ms <= 3000; ++ms) rtf.observe(9.0 + 1e-3 * ms, t0 + milliseconds(3000 + ms));
  EXPECT_NEAR(*rtf.value(), 1.0, 0.02) << "the window forgets the fast start";
  // A new run: the clock goes back to 0.
  rtf.observe(0.0, t0 + milliseconds(6001));
  EXPECT_FALSE(rtf.value().has_value());
}

// --- the server, over real loopback sockets -------------------------------------------------

using test::connect_to;
using test::recv_exact;
using test::send_all;

// An HTTP/1.1 exchange; the server closes after the response.
std::string http_get(std::uint16_t port, const std::string& path,
                     const std::string& host = "127.0.0.1") {
  const int fd = connect_to(port);
  if (fd < 0) return "";
  send_all(fd, "GET " + path + " HTTP/1.1\r\nHost: " + host + ":" + std::to_string(port) +
                   "\r\nConnection: close\r\n\r\n");
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = ::recv(fd, buf, sizeof buf, 0)) > 0) out.append(buf, static_cast<std::size_t>(n));
  ::close(fd);
  return out;
}

// A minimal WebSocket client: handshake, then unmasked frames from the server.
class WsClient {
 public:
  explicit WsClient(std::uint16_t port) : fd_(connect_to(port)) {
    if (fd_ < 0) return;
    send_all(fd_, "GET /ws HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                      "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                      "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                      "Sec-WebSocket-Version: 13\r\n\r\n");
    std::string c;
    while (response_.find("\r\n\r\n") == std::string::npos && recv_exact(fd_, c, 1)) {
      response_ += c;
    }
  }
  ~WsClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  const std::string& response() const { return response_; }
  // Returns {opcode, payload}; opcode -1 on a read error.
  std::pair<int, std::string> frame() { return test::read_frame(fd_); }
  // Answers the server's close (a client frame is masked; an all-zero mask keeps it readable).
  void send_close() { send_all(fd_, std::string("\x88\x80\0\0\0\0", 6)); }

 private:
  int fd_;
  std::string response_;
};

TEST(Server, ServesThePageOnLoopbackAndRefusesOtherHosts) {
  Server server("<html><canvas></canvas></html>", 0, [] { return std::string("{\"a\":1}"); });
  ASSERT_GT(server.port(), 0);
  const std::string page = http_get(server.port(), "/");
  EXPECT_NE(page.find("200 OK"), std::string::npos) << page;
  EXPECT_NE(page.find("text/html"), std::string::npos) << page;
  EXPECT_NE(page.find("<canvas></canvas>"), std::string::npos) << page;
  EXPECT_NE(http_get(server.port(), "/state").find("{\"a\":1}"), std::string::npos);
  EXPECT_NE(http_get(server.port(), "/nothing").find("404"), std::string::npos);
  EXPECT_NE(http_get(server.port(), "/", "localhost").find("200 OK"), std::string::npos);
  EXPECT_NE(http_get(server.port(), "/", "attacker.example").find("403"), std::string::npos);
  server.stop();
  EXPECT_LT(connect_to(server.port()), 0) << "still listening after stop()";
}

TEST(Server, PortInUseIsAnError) {
  Server first("x", 0, nullptr);
  EXPECT_THROW(Server("x", first.port(), nullptr), std::runtime_error);
}

TEST(Server, PushesTheSnapshotOnOpenThenBroadcastsThenCloses) {
  Server server("x", 0, [] { return std::string("{\"type\":\"snapshot\"}"); });
  WsClient client(server.port());
  ASSERT_NE(client.response().find("101"), std::string::npos) << client.response();
  const auto first = client.frame();
  EXPECT_EQ(first.first, 1);  // text
  EXPECT_EQ(first.second, "{\"type\":\"snapshot\"}");
  for (int i = 0; i < 100 && server.clients() == 0; ++i)
    std::this_thread::sleep_for(milliseconds(10));
  EXPECT_EQ(server.clients(), 1u);
  const std::string big(70000, 'z');  // a 64-bit length frame
  server.broadcast("{\"type\":\"state\"}");
  server.broadcast(big);
  EXPECT_EQ(client.frame().second, "{\"type\":\"state\"}");
  EXPECT_EQ(client.frame().second, big);
  // stop() sends the close frame (going away) after what was queued.
  std::thread stopper([&] { server.stop(); });
  const auto close = client.frame();
  EXPECT_EQ(close.first, 8);
  client.send_close();
  stopper.join();
}

TEST(Server, RefusesAWebSocketOnAnotherPath) {
  Server server("x", 0, nullptr);
  const int fd = connect_to(server.port());
  ASSERT_GE(fd, 0);
  send_all(fd,
           "GET /other HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
           "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
           "Sec-WebSocket-Version: 13\r\n\r\n");
  std::string line;
  char c;
  while (::recv(fd, &c, 1, 0) == 1 && c != '\n') line += c;
  ::close(fd);
  EXPECT_EQ(line.find("101"), std::string::npos) << line;
  EXPECT_EQ(server.clients(), 0u);
}

}  // namespace
}  // namespace uav::viewer
