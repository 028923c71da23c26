// The Foxglove side of the viewer without DDS: the scene and frame transform messages are valid
// for Foxglove's schemas and carry the vehicle, the person, the obstacles and the beams where they
// are; the server speaks foxglove.websocket.v1 over real loopback sockets (serverInfo, advertise,
// subscribe, messageData, time, latched channels, unsubscribe, status errors, refusals).
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "foxglove_scene.hpp"
#include "foxglove_server.hpp"
#include "loopback_client.hpp"

namespace uav::viewer::foxglove {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;

// The part of JSON Schema that Foxglove's schemas use: type, properties, required, items,
// oneOf of consts, minimum, maximum. Returns "" when `v` is valid, else where it is not.
std::string invalid(const json& schema, const json& v, const std::string& at = "$") {
  if (schema.contains("oneOf")) {
    for (const json& option : schema["oneOf"]) {
      if (option.contains("const") && option["const"] == v) return "";
    }
    return at + ": none of oneOf matches " + v.dump();
  }
  const std::string type = schema.value("type", "");
  if (type == "object") {
    if (!v.is_object()) return at + ": not an object";
    for (const json& key : schema.value("required", json::array())) {
      if (!v.contains(key.get<std::string>())) return at + ": no " + key.get<std::string>();
    }
    const json properties = schema.value("properties", json::object());
    for (const auto& [key, sub] : properties.items()) {
      if (!v.contains(key)) continue;
      if (auto why = invalid(sub, v[key], at + "." + key); !why.empty()) return why;
    }
  } else if (type == "array") {
    if (!v.is_array()) return at + ": not an array";
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (auto why = invalid(schema["items"], v[i], at + "[" + std::to_string(i) + "]");
          !why.empty())
        return why;
    }
  } else if (type == "number") {
    if (!v.is_number()) return at + ": not a number";
  } else if (type == "integer") {
    if (!v.is_number_integer()) return at + ": not an integer";
  } else if (type == "string") {
    if (!v.is_string()) return at + ": not a string";
  } else if (type == "boolean") {
    if (!v.is_boolean()) return at + ": not a boolean";
  }
  if (v.is_number() && schema.contains("minimum") && v.get<double>() < schema["minimum"])
    return at + ": below its minimum";
  if (v.is_number() && schema.contains("maximum") && v.get<double>() > schema["maximum"])
    return at + ": above its maximum";
  return "";
}

const json& entity_of(const json& update, const std::string& id) {
  for (const json& e : update["entities"]) {
    if (e["id"] == id) return e;
  }
  static const json none;
  ADD_FAILURE() << "no entity " << id << " in " << update.dump().substr(0, 300);
  return none;
}

Scene::State moving_state() {
  Scene::State s;
  s.sim_time_s = 2.5;
  VehicleView v;
  v.tick = 250;
  v.time_s = 2.5;
  v.position_m = {1.0, 2.0, 1.5};
  v.yaw_rad = 0.5;
  v.roll_rad = 0.05;
  s.vehicle = v;
  TargetView t;
  t.tick = 249;
  t.time_s = 2.49;
  t.x_m = 2.0;
  t.y_m = 2.0;
  t.yaw_rad = 0.3;
  s.target = t;
  BeamsView b;
  b.tick = 250;
  b.time_s = 2.5;
  b.range_max_m = 2.0;
  for (std::size_t i = 0; i < 8; ++i) {
    b.beams[i].origin_m = {1.0, 2.0, 1.5};
    b.beams[i].end_m = {1.0 + 2.0 * std::cos(0.5 + 0.3 * i), 2.0 + 2.0 * std::sin(0.5 + 0.3 * i),
                        1.5};
    b.beams[i].range_m = 2.0;
  }
  b.beams[3].hit = true;
  b.beams[3].range_m = 0.8;
  b.beams[3].end_m = {1.8, 2.0, 1.5};
  s.beams = b;
  s.setpoint = {{0.8, 2.0, 1.5}};
  s.stage = std::make_pair(std::string("follow"), std::string("target seen"));
  return s;
}

TEST(FoxgloveScene, QuaternionOfZyxAngles) {
  const auto q = quaternion_zyx(0.0, 0.0, 1.0);
  EXPECT_NEAR(q[0], 0.0, 1e-12);
  EXPECT_NEAR(q[1], 0.0, 1e-12);
  EXPECT_NEAR(q[2], std::sin(0.5), 1e-12);
  EXPECT_NEAR(q[3], std::cos(0.5), 1e-12);
  // Yaw applied after pitch after roll: q = qz * qy * qx.
  const double r = 0.3, p = -0.2, y = 2.0;
  const auto g = quaternion_zyx(r, p, y);
  const std::array<double, 4> qx = {std::sin(r / 2), 0, 0, std::cos(r / 2)};
  const std::array<double, 4> qy = {0, std::sin(p / 2), 0, std::cos(p / 2)};
  const std::array<double, 4> qz = {0, 0, std::sin(y / 2), std::cos(y / 2)};
  const auto mul = [](const std::array<double, 4>& a, const std::array<double, 4>& b) {
    return std::array<double, 4>{a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
                                 a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
                                 a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
                                 a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]};
  };
  const auto want = mul(qz, mul(qy, qx));
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(g[i], want[i], 1e-12) << i;
}

TEST(FoxgloveScene, TheSchemasAreFoxglovesAndCompact) {
  const json scene = json::parse(scene_update_schema());
  EXPECT_EQ(scene["title"], "foxglove.SceneUpdate");
  EXPECT_EQ(json::parse(frame_transform_schema())["title"], "foxglove.FrameTransform");
  EXPECT_EQ(scene_update_schema().find('\n'), std::string::npos);
}

TEST(FoxgloveScene, MovingPartsAreValidAndWhereTheyAre) {
  const json schema = json::parse(scene_update_schema());
  const json empty = json::parse(scene_update_json(Scene::State{}, VehicleLook{}));
  EXPECT_EQ(invalid(schema, empty), "");
  EXPECT_TRUE(empty["entities"].empty());

  const json u = json::parse(scene_update_json(moving_state(), VehicleLook{0.2, 0.35}));
  EXPECT_EQ(invalid(schema, u), "");
  json broken = u;  // the check itself catches a missing field and a wrong type
  broken["entities"][0].erase("lifetime");
  EXPECT_NE(invalid(schema, broken), "");
  broken = u;
  broken["entities"][0]["cubes"][0]["size"]["x"] = "big";
  EXPECT_NE(invalid(schema, broken), "");
  const json& vehicle = entity_of(u, "vehicle");
  EXPECT_EQ(vehicle["frame_id"], "world");
  EXPECT_EQ(vehicle["timestamp"]["sec"], 2);
  EXPECT_EQ(vehicle["timestamp"]["nsec"], 500000000);
  ASSERT_EQ(vehicle["cubes"].size(), 1u);
  EXPECT_DOUBLE_EQ(vehicle["cubes"][0]["pose"]["position"]["x"], 1.0);
  EXPECT_DOUBLE_EQ(vehicle["cubes"][0]["pose"]["position"]["z"], 1.5);
  const auto q = quaternion_zyx(0.05, 0.0, 0.5);
  EXPECT_DOUBLE_EQ(vehicle["cubes"][0]["pose"]["orientation"]["z"], q[2]);
  EXPECT_EQ(vehicle["cylinders"].size(), 4u);  // the rotors
  EXPECT_EQ(vehicle["arrows"].size(), 1u);     // the heading
  for (const json& rotor : vehicle["cylinders"]) {
    const double dx = rotor["pose"]["position"]["x"].get<double>() - 1.0;
    const double dy = rotor["pose"]["position"]["y"].get<double>() - 2.0;
    const double dz = rotor["pose"]["position"]["z"].get<double>() - 1.5;
    EXPECT_NEAR(std::sqrt(dx * dx + dy * dy + dz * dz), std::hypot(0.2, 0.03), 1e-9);
  }
  const json& person = entity_of(u, "person");
  ASSERT_EQ(person["cylinders"].size(), 1u);
  EXPECT_DOUBLE_EQ(person["cylinders"][0]["pose"]["position"]["x"], 2.0);
  EXPECT_DOUBLE_EQ(person["cylinders"][0]["pose"]["position"]["z"], 0.75);
  const json& beams = entity_of(u, "beams");
  ASSERT_EQ(beams["lines"].size(), 8u);
  const json& hit = beams["lines"][3];
  EXPECT_DOUBLE_EQ(hit["points"][0]["x"], 1.0);
  EXPECT_DOUBLE_EQ(hit["points"][1]["x"], 1.8);
  EXPECT_GT(hit["color"]["r"].get<double>(), 0.8);  // a hit is red
  EXPECT_LT(beams["lines"][0]["color"]["r"].get<double>(), 0.5);
  EXPECT_EQ(beams["spheres"].size(), 1u);  // one hit
  const json& setpoint = entity_of(u, "setpoint");
  EXPECT_DOUBLE_EQ(setpoint["spheres"][0]["pose"]["position"]["x"], 0.8);
  const json& status = entity_of(u, "status");
  EXPECT_EQ(status["texts"][0]["text"], "follow, 1.00 m");
}

TEST(FoxgloveScene, WorldHasTheObstaclesMapAndPath) {
  std::vector<Solid> obstacles(2);
  obstacles[0].shape = Solid::Shape::kCylinder;
  obstacles[0].centre_m = {4.0, -1.6, 1.5};
  obstacles[0].size_m = {0.7, 0.7, 3.0};
  obstacles[0].kind = "cylinder";
  obstacles[1].centre_m = {6.5, -0.5, 1.5};
  obstacles[1].size_m = {0.6, 0.6, 3.0};
  obstacles[1].yaw_rad = 0.4;
  obstacles[1].kind = "box";
  std::vector<Solid> cells(3);
  Scene::Path path;
  path.planner = "rrt_connect";
  path.x_m = {0.0, 1.0, 2.0};
  path.y_m = {0.0, 0.5, 0.0};
  const json u = json::parse(world_update_json(obstacles, cells, path, 0.0));
  EXPECT_EQ(invalid(json::parse(scene_update_schema()), u), "");
  const json& c = entity_of(u, "obstacle/0");
  ASSERT_EQ(c["cylinders"].size(), 1u);
  EXPECT_DOUBLE_EQ(c["cylinders"][0]["size"]["x"], 0.7);
  EXPECT_DOUBLE_EQ(c["cylinders"][0]["pose"]["position"]["y"], -1.6);
  EXPECT_EQ(c["metadata"][0]["value"], "cylinder");
  const json& b = entity_of(u, "obstacle/1");
  ASSERT_EQ(b["cubes"].size(), 1u);
  EXPECT_DOUBLE_EQ(b["cubes"][0]["pose"]["orientation"]["z"], std::sin(0.2));
  EXPECT_EQ(entity_of(u, "map")["cubes"].size(), 3u);
  const json& p = entity_of(u, "path");
  ASSERT_EQ(p["lines"].size(), 1u);
  EXPECT_EQ(p["lines"][0]["points"].size(), 3u);
  // No map, no path: only the obstacles.
  EXPECT_EQ(json::parse(world_update_json(obstacles, {}, Scene::Path{}, 0.0))["entities"].size(),
            2u);
}

TEST(FoxgloveScene, FrameTransformOfTheVehicle) {
  EXPECT_EQ(frame_transform_json(Scene::State{}), "");
  const json t = json::parse(frame_transform_json(moving_state()));
  EXPECT_EQ(invalid(json::parse(frame_transform_schema()), t), "");
  EXPECT_EQ(t["parent_frame_id"], "world");
  EXPECT_EQ(t["child_frame_id"], "vehicle");
  EXPECT_DOUBLE_EQ(t["translation"]["y"], 2.0);
  EXPECT_DOUBLE_EQ(t["rotation"]["w"], quaternion_zyx(0.05, 0.0, 0.5)[3]);
}

TEST(FoxgloveScene, LogTimes) {
  EXPECT_EQ(time_ns(1.25), 1250000000u);
  EXPECT_EQ(time_ns(-1.0), 0u);
  EXPECT_EQ(time_ns(std::nan("")), 0u);
}

TEST(FoxgloveFrames, LittleEndianLayout) {
  const std::string m = message_frame(0x01020304u, 0x1122334455667788ull, "ab");
  ASSERT_EQ(m.size(), 15u);
  EXPECT_EQ(m[0], '\x01');
  EXPECT_EQ(m.substr(1, 4), std::string("\x04\x03\x02\x01", 4));
  EXPECT_EQ(m.substr(5, 8), std::string("\x88\x77\x66\x55\x44\x33\x22\x11", 8));
  EXPECT_EQ(m.substr(13), "ab");
  const std::string t = time_frame(5);
  ASSERT_EQ(t.size(), 9u);
  EXPECT_EQ(t[0], '\x02');
  EXPECT_EQ(t[1], '\x05');
}

// --- the server, over real loopback sockets -------------------------------------------------

using test::connect_to;
using test::recv_exact;
using test::send_all;

std::string handshake(std::uint16_t port, const std::string& extra_headers,
                      const std::string& host = "127.0.0.1") {
  return "GET / HTTP/1.1\r\nHost: " + host + ":" + std::to_string(port) +
         "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
         "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n" +
         extra_headers + "\r\n";
}

// A WebSocket client asking for the Foxglove subprotocol: masked text frames out, frames in.
class Client {
 public:
  explicit Client(std::uint16_t port, const std::string& host = "127.0.0.1",
                  const std::string& protocol = kSubprotocol)
      : fd_(connect_to(port)) {
    if (fd_ < 0) return;
    send_all(fd_,
             handshake(port, protocol.empty() ? "" : "Sec-WebSocket-Protocol: " + protocol + "\r\n",
                       host));
    std::string c;
    while (response_.find("\r\n\r\n") == std::string::npos && recv_exact(fd_, c, 1)) {
      response_ += c;
    }
    if (response_.find("Content-Length") != std::string::npos) {
      // A refusal carries a body: read it too.
      const std::size_t at = response_.find("Content-Length: ") + 16;
      const std::size_t n = std::stoul(response_.substr(at));
      std::string body;
      if (recv_exact(fd_, body, n)) response_ += body;
    }
  }
  ~Client() {
    if (fd_ >= 0) ::close(fd_);
  }
  const std::string& response() const { return response_; }
  std::pair<int, std::string> frame() { return test::read_frame(fd_); }
  json text() {
    const auto f = frame();
    EXPECT_EQ(f.first, 1) << f.second;
    return f.first == 1 ? json::parse(f.second) : json();
  }
  void send_text(const std::string& s) {
    std::string f = "\x81";
    // An all-zero mask keeps the payload as it is.
    if (s.size() < 126) {
      f += static_cast<char>(0x80 | s.size());
    } else {
      f += static_cast<char>(0x80 | 126);
      f += static_cast<char>((s.size() >> 8) & 0xff);
      f += static_cast<char>(s.size() & 0xff);
    }
    f += std::string(4, '\0');
    send_all(fd_, f + s);
  }
  void send_close() { send_all(fd_, std::string("\x88\x80\0\0\0\0", 6)); }

 private:
  int fd_;
  std::string response_;
};

std::vector<Channel> channels() {
  return {{"vehicle/state", "cdr", "uav::msg::VehicleState", "module uav {};", "omgidl", false},
          {"world/octomap", "cdr", "uav::msg::OctomapMsg", "module uav {};", "omgidl", true},
          {"viewer/scene", "json", "foxglove.SceneUpdate", "{}", "jsonschema", false}};
}

std::uint32_t u32(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[at + i]);
  return v;
}
std::uint64_t u64(const std::string& s, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(s[at + i]);
  return v;
}

void wait_until(const std::function<bool()>& pred) {
  for (int i = 0; i < 300 && !pred(); ++i) std::this_thread::sleep_for(milliseconds(10));
}

TEST(FoxgloveServer, InfoAdvertiseSubscribeMessagesTimeUnsubscribe) {
  Server server(channels(), "127.0.0.1", 0, "uav_viewer", {{"scenario", "s3"}});
  ASSERT_GT(server.port(), 0);
  EXPECT_EQ(server.channel_id("world/octomap"), 2u);
  EXPECT_FALSE(server.channel_id("nothing"));
  // Latched before anyone connects: kept for later subscribers.
  server.publish(2, 7, "map-1");
  server.publish(2, 8, "map-2");  // replaces map-1 (same latch key)
  server.publish(1, 9, "nobody wants this");
  server.publish_time(1000);

  Client c(server.port());
  ASSERT_NE(c.response().find("101"), std::string::npos) << c.response();
  EXPECT_NE(c.response().find("Sec-WebSocket-Protocol: foxglove.websocket.v1"), std::string::npos)
      << c.response();
  const json info = c.text();
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "uav_viewer");
  EXPECT_EQ(info["capabilities"], json::array({"time"}));
  EXPECT_EQ(info["metadata"]["scenario"], "s3");
  EXPECT_TRUE(info["sessionId"].is_string());
  const json adv = c.text();
  EXPECT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"].size(), 3u);
  EXPECT_EQ(adv["channels"][0]["id"], 1);
  EXPECT_EQ(adv["channels"][0]["topic"], "vehicle/state");
  EXPECT_EQ(adv["channels"][0]["encoding"], "cdr");
  EXPECT_EQ(adv["channels"][0]["schemaName"], "uav::msg::VehicleState");
  EXPECT_EQ(adv["channels"][0]["schemaEncoding"], "omgidl");
  EXPECT_EQ(adv["channels"][2]["schemaEncoding"], "jsonschema");
  const auto t = c.frame();  // the time already known
  ASSERT_EQ(t.first, 2);
  EXPECT_EQ(t.second[0], '\x02');
  EXPECT_EQ(u64(t.second, 1), 1000u);

  EXPECT_FALSE(server.wanted(1));
  c.send_text(
      R"({"op":"subscribe","subscriptions":[{"id":7,"channelId":1},{"id":8,"channelId":2}]})");
  // The latched channel's kept message comes at once.
  const auto kept = c.frame();
  ASSERT_EQ(kept.first, 2);
  EXPECT_EQ(u32(kept.second, 1), 8u);
  EXPECT_EQ(u64(kept.second, 5), 8u);
  EXPECT_EQ(kept.second.substr(13), "map-2");
  wait_until([&] { return server.wanted(1); });
  EXPECT_TRUE(server.wanted(1));
  EXPECT_FALSE(server.wanted(3));
  EXPECT_FALSE(server.wanted(0));
  EXPECT_FALSE(server.wanted(99));

  server.publish(1, 123456789012ull, std::string("\x00\x01\x00\x00state", 9));
  const auto m = c.frame();
  ASSERT_EQ(m.first, 2);
  EXPECT_EQ(m.second[0], '\x01');
  EXPECT_EQ(u32(m.second, 1), 7u);
  EXPECT_EQ(u64(m.second, 5), 123456789012ull);
  EXPECT_EQ(m.second.substr(13), std::string("\x00\x01\x00\x00state", 9));
  server.publish_time(2000);
  EXPECT_EQ(u64(c.frame().second, 1), 2000u);

  c.send_text(R"({"op":"unsubscribe","subscriptionIds":[7]})");
  wait_until([&] { return !server.wanted(1); });
  EXPECT_FALSE(server.wanted(1));
  server.publish(1, 1, "gone");
  server.publish(2, 3, "map-3");  // still subscribed (8)
  const auto next = c.frame();
  EXPECT_EQ(u32(next.second, 1), 8u);
  EXPECT_EQ(next.second.substr(13), "map-3");

  std::thread stopper([&] { server.stop(); });
  EXPECT_EQ(c.frame().first, 8);  // close, going away
  c.send_close();
  stopper.join();
}

TEST(FoxgloveServer, ErrorsInWhatTheClientSendsAreStatusMessages) {
  Server server(channels(), "127.0.0.1", 0, "uav_viewer");
  Client c(server.port());
  c.text();  // serverInfo
  c.text();  // advertise
  c.send_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":42}]})");
  json s = c.text();
  EXPECT_EQ(s["op"], "status");
  EXPECT_EQ(s["level"], 2);
  EXPECT_NE(s["message"].get<std::string>().find("no channel 42"), std::string::npos);
  c.send_text(
      R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1},{"id":1,"channelId":2}]})");
  s = c.text();
  EXPECT_NE(s["message"].get<std::string>().find("already in use"), std::string::npos) << s;
  c.send_text(R"({"op":"subscribe","subscriptions":[{"id":-1,"channelId":1}]})");
  EXPECT_EQ(c.text()["level"], 2);
  c.send_text(R"({"op":"unsubscribe","subscriptionIds":[5]})");
  s = c.text();
  EXPECT_EQ(s["level"], 1);
  EXPECT_NE(s["message"].get<std::string>().find("no subscription 5"), std::string::npos);
  c.send_text(R"({"op":"advertise","channels":[]})");
  s = c.text();
  EXPECT_NE(s["message"].get<std::string>().find("'advertise' is not supported"),
            std::string::npos);
  c.send_text("not json");
  EXPECT_EQ(c.text()["level"], 2);
  // The valid subscription of the second message still stands.
  wait_until([&] { return server.wanted(1); });
  EXPECT_TRUE(server.wanted(1));
  EXPECT_FALSE(server.wanted(2));
  std::thread stopper([&] { server.stop(); });
  EXPECT_EQ(c.frame().first, 8);
  c.send_close();
  stopper.join();
  EXPECT_EQ(server.clients(), 0u);
}

TEST(FoxgloveServer, RefusesOtherHostsAndClientsWithoutTheSubprotocol) {
  Server server(channels(), "127.0.0.1", 0, "uav_viewer");
  const Client none(server.port(), "127.0.0.1", "");
  EXPECT_NE(none.response().find("400"), std::string::npos) << none.response();
  EXPECT_NE(none.response().find("foxglove.websocket.v1"), std::string::npos) << none.response();
  const Client other(server.port(), "127.0.0.1", "something.else");
  EXPECT_NE(other.response().find("400"), std::string::npos) << other.response();
  const Client rebinding(server.port(), "attacker.example");
  EXPECT_NE(rebinding.response().find("403"), std::string::npos) << rebinding.response();
  const Client local(server.port(), "localhost");
  EXPECT_NE(local.response().find("101"), std::string::npos) << local.response();
  wait_until([&] { return server.clients() == 1; });
  EXPECT_EQ(server.clients(), 1u);
}

TEST(FoxgloveServer, BadAddressOrPortInUseIsAnError) {
  EXPECT_THROW(Server(channels(), "not-an-address", 0, "x"), std::runtime_error);
  Server first(channels(), "127.0.0.1", 0, "x");
  try {
    Server second(channels(), "127.0.0.1", first.port(), "x");
    FAIL() << "bound a port in use";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(first.port())),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(first.publish(0, 0, "x"), std::out_of_range);
}

}  // namespace
}  // namespace uav::viewer::foxglove
