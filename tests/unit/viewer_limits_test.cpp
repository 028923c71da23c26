// What a hostile client of the live view cannot do (services/viewer/src/client_limits.hpp): the
// JSON depth and message size limits, the Origin check, the per-client queue that drops the
// oldest, the connection cap and the subscription cap, on their own and through both servers
// (the page's and the Foxglove one) over real loopback sockets. No assertion on timing: a test
// waits for what must happen, then checks counts.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "client_limits.hpp"
#include "foxglove_server.hpp"
#include "foxglove_session.hpp"
#include "loopback_client.hpp"
#include "viewer.hpp"

namespace uav::viewer {
namespace {

using nlohmann::json;

std::string nested(std::size_t depth) { return std::string(depth, '[') + std::string(depth, ']'); }

// The subscribe message that crashed the viewer: 200 kB, 100000 levels.
std::string deep_subscribe(std::size_t depth = 100000) {
  return R"({"op":"subscribe","subscriptions":)" + nested(depth) + "}";
}

void wait_until(const std::function<bool()>& pred) {
  for (int i = 0; i < 1000 && !pred(); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
}

// --- the limits on their own -----------------------------------------------------------------

TEST(JsonDepth, NestingPastTheLimitIsRefusedStringsDoNotCount) {
  EXPECT_EQ(kMaxJsonDepth, 64u);
  EXPECT_TRUE(json_depth_within(nested(64), kMaxJsonDepth));
  EXPECT_FALSE(json_depth_within(nested(65), kMaxJsonDepth));
  EXPECT_FALSE(json_depth_within(deep_subscribe(), kMaxJsonDepth));
  EXPECT_TRUE(json_depth_within(deep_subscribe(63), kMaxJsonDepth));  // 63 + the outer object
  EXPECT_FALSE(json_depth_within(deep_subscribe(64), kMaxJsonDepth));
  // Objects count as arrays do; siblings do not add up.
  EXPECT_FALSE(json_depth_within(R"({"a":{"b":[1]}})", 2));
  EXPECT_TRUE(json_depth_within(R"({"a":[1],"b":[2],"c":{"d":3}})", 2));
  // Brackets in strings, escaped quotes included, are text.
  EXPECT_TRUE(json_depth_within(R"({"a":"[[[[{{{{"})", 1));
  EXPECT_TRUE(json_depth_within(R"({"a":"\"[[[[\\"})", 1));
  EXPECT_FALSE(json_depth_within(R"({"a":"\\",  "b":[[1]]})", 2));
  EXPECT_TRUE(json_depth_within("", 0));
  EXPECT_TRUE(json_depth_within("]]]]", 0));  // not JSON, but not deep either: the parser says no
}

TEST(Origin, LoopbackOriginsAnyPortNoPath) {
  for (const char* o : {"http://127.0.0.1", "http://127.0.0.1:8765", "https://localhost:3000",
                        "http://LOCALHOST:80", "http://[::1]:8766", "http://[::1]"}) {
    EXPECT_TRUE(loopback_origin(o)) << o;
    EXPECT_TRUE(origin_allowed(o, {})) << o;
  }
  for (const char* o : {"https://evil.example", "http://127.0.0.1.evil.example",
                        "http://localhost.evil.example:80", "http://127.0.0.2", "null", "file://",
                        "ws://127.0.0.1", "http://127.0.0.1:80/path", "http://127.0.0.1:port",
                        "http://evil@127.0.0.1", "http://[::1", "127.0.0.1", "http://0.0.0.0"}) {
    EXPECT_FALSE(loopback_origin(o)) << o;
    EXPECT_FALSE(origin_allowed(o, {})) << o;
  }
  // No Origin: not a browser (Foxglove's desktop application, a script).
  EXPECT_TRUE(origin_allowed("", {}));
  // --allow-origin: exact, case insensitive, a trailing slash ignored.
  const std::vector<std::string> allowed = {"https://app.foxglove.dev/", "null"};
  EXPECT_TRUE(origin_allowed("https://app.foxglove.dev", allowed));
  EXPECT_TRUE(origin_allowed("HTTPS://APP.FOXGLOVE.DEV", allowed));
  EXPECT_TRUE(origin_allowed("null", allowed));
  EXPECT_FALSE(origin_allowed("https://app.foxglove.dev.evil.example", allowed));
  EXPECT_FALSE(origin_allowed("http://app.foxglove.dev", allowed));
}

SendQueue::Message message(const std::string& body, const std::string& key = {}) {
  SendQueue::Message m;
  m.body = std::make_shared<const std::string>(body);
  m.key = key;
  return m;
}

std::vector<std::string> drain(SendQueue& q) {
  std::vector<std::string> out;
  while (auto m = q.pop()) out.push_back(m->text());
  return out;
}

TEST(SendQueue, PastItsBytesTheOldestAreDropped) {
  SendQueue q(10, 100);
  EXPECT_EQ(q.push(message("aaaa")), 0u);
  EXPECT_EQ(q.push(message("bbbb")), 0u);
  EXPECT_EQ(q.bytes(), 8u);
  EXPECT_EQ(q.push(message("cccc")), 1u);  // 12 > 10: "aaaa" goes
  EXPECT_EQ(q.bytes(), 8u);
  EXPECT_EQ(q.dropped(), 1u);
  EXPECT_EQ(drain(q), (std::vector<std::string>{"bbbb", "cccc"}));
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.bytes(), 0u);
  // The newest stays whatever its size, alone.
  q.push(message("dd"));
  EXPECT_EQ(q.push(message(std::string(50, 'e'))), 1u);
  EXPECT_EQ(q.size(), 1u);
  EXPECT_EQ(q.bytes(), 50u);
  EXPECT_EQ(drain(q), (std::vector<std::string>{std::string(50, 'e')}));
}

TEST(SendQueue, PastItsCountTheOldestAreDropped) {
  SendQueue q(1u << 20, 3);
  for (int i = 0; i < 10; ++i) q.push(message(std::to_string(i)));
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.dropped(), 7u);
  EXPECT_EQ(drain(q), (std::vector<std::string>{"7", "8", "9"}));
  EXPECT_EQ(kMaxQueuedMessages, 4096u);
  EXPECT_EQ(kPageQueueBytes, 4u << 20);
  EXPECT_EQ(kFoxgloveQueueBytes, 16u << 20);
}

TEST(SendQueue, AKeyedMessageReplacesTheQueuedOneOfItsKey) {
  SendQueue q(1000, 100);
  q.push(message("snapshot-1", "snapshot"));
  q.push(message("state-1", "state"));
  q.push(message("plain-1"));
  EXPECT_EQ(q.push(message("state-2", "state")), 1u);
  EXPECT_EQ(q.push(message("state-3", "state")), 1u);
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.bytes(), std::string("snapshot-1plain-1state-3").size());
  EXPECT_EQ(drain(q), (std::vector<std::string>{"snapshot-1", "plain-1", "state-3"}));
  // Once sent, a key is free again; heads are per message, bodies shared.
  auto shared = std::make_shared<const std::string>("payload");
  SendQueue::Message a{"A:", shared, true, "k"}, b{"B:", shared, true, "k"};
  q.push(a);
  EXPECT_EQ(drain(q), (std::vector<std::string>{"A:payload"}));
  q.push(a);
  q.push(b);
  EXPECT_EQ(drain(q), (std::vector<std::string>{"B:payload"}));
  // A million replacements of one key hold one message (and no growing leftovers).
  for (int i = 0; i < 1000000; ++i) q.push(message(std::to_string(i), "tf"));
  EXPECT_EQ(q.size(), 1u);
  EXPECT_EQ(drain(q), (std::vector<std::string>{"999999"}));
}

// --- Foxglove: the handling of a client's message ----------------------------------------------

namespace fg = foxglove;

std::string status_text(const std::string& status) {
  const json j = json::parse(status);
  EXPECT_EQ(j["op"], "status");
  return j["message"].get<std::string>();
}

TEST(FoxgloveSession, TheDeepMessageIsRefusedUnreadAndTheSessionGoesOn) {
  fg::Session s(3, fg::default_limits());
  // 200 kB: past the size limit first (the server closes such a connection before this).
  const auto big = s.handle(deep_subscribe(), false);
  ASSERT_EQ(big.statuses.size(), 1u);
  EXPECT_NE(status_text(big.statuses[0]).find("at most 65536"), std::string::npos);
  // Under it, 30000 levels deep; and 100000 with a larger size limit: refused unparsed.
  const auto deep = s.handle(deep_subscribe(30000), false);
  ASSERT_EQ(deep.statuses.size(), 1u);
  EXPECT_NE(status_text(deep.statuses[0]).find("nested deeper than 64"), std::string::npos);
  EXPECT_TRUE(deep.subscribed.empty());
  Limits large = fg::default_limits();
  large.max_message_bytes = 1u << 20;
  fg::Session l(3, large);
  const auto deepest = l.handle(deep_subscribe(), false);
  ASSERT_EQ(deepest.statuses.size(), 1u);
  EXPECT_NE(status_text(deepest.statuses[0]).find("nested deeper than 64"), std::string::npos);
  // 64 levels are parsed: the error is then about what the list holds, quoted short.
  const auto within = s.handle(deep_subscribe(63), false);
  ASSERT_EQ(within.statuses.size(), 1u);
  EXPECT_NE(status_text(within.statuses[0]).find("unsigned 32-bit id"), std::string::npos);
  EXPECT_LT(within.statuses[0].size(), 300u);
  const auto ok = s.handle(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":2}]})", false);
  EXPECT_TRUE(ok.statuses.empty());
  ASSERT_EQ(ok.subscribed.size(), 1u);
  EXPECT_EQ(ok.subscribed[0], std::make_pair(1u, 2u));
}

TEST(FoxgloveSession, TooLargeAndBinaryMessagesAreRefused) {
  fg::Session s(3, fg::default_limits());
  EXPECT_EQ(kMaxMessageBytes, 64u * 1024);
  std::string big = R"({"op":"subscribe","subscriptions":[)";
  while (big.size() <= kMaxMessageBytes) big += R"({"id":1,"channelId":1},)";
  big += R"({"id":1,"channelId":1}]})";
  const auto o = s.handle(big, false);
  ASSERT_EQ(o.statuses.size(), 1u);
  EXPECT_NE(status_text(o.statuses[0]).find("at most 65536"), std::string::npos);
  EXPECT_TRUE(s.subscriptions().empty());
  const auto b = s.handle("\x01\x02", true);
  ASSERT_EQ(b.statuses.size(), 1u);
  EXPECT_NE(status_text(b.statuses[0]).find("binary"), std::string::npos);
}

std::string subscribe(std::uint32_t first, std::uint32_t n, std::uint32_t channel = 1) {
  json subs = json::array();
  for (std::uint32_t i = 0; i < n; ++i) subs.push_back({{"id", first + i}, {"channelId", channel}});
  return json({{"op", "subscribe"}, {"subscriptions", subs}}).dump();
}

TEST(FoxgloveSession, AtMost1024SubscriptionsPerConnection) {
  EXPECT_EQ(kMaxSubscriptions, 1024u);
  fg::Session s(3, fg::default_limits());
  std::size_t added = 0;
  for (std::uint32_t first = 0; first < 1000; first += 500) {
    const auto o = s.handle(subscribe(first, 500), false);
    EXPECT_TRUE(o.statuses.empty());
    added += o.subscribed.size();
  }
  const auto o = s.handle(subscribe(1000, 500), false);
  added += o.subscribed.size();
  EXPECT_EQ(added, 1024u);
  EXPECT_EQ(s.subscriptions().size(), 1024u);
  ASSERT_EQ(o.statuses.size(), 1u);
  EXPECT_NE(status_text(o.statuses[0])
                .find("at most 1024 subscriptions per connection: 476 "
                      "refused"),
            std::string::npos)
      << o.statuses[0];
  // Unsubscribing makes room again.
  const auto u = s.handle(R"({"op":"unsubscribe","subscriptionIds":[0,1]})", false);
  EXPECT_EQ(u.unsubscribed, (std::vector<std::uint32_t>{1, 1}));
  EXPECT_EQ(s.handle(subscribe(5000, 3), false).subscribed.size(), 2u);
}

TEST(FoxgloveSession, AMessageOfManyErrorsIsAnsweredByFewStatuses) {
  fg::Session s(3, fg::default_limits());
  const auto o = s.handle(subscribe(0, 2000, 99), false);
  ASSERT_EQ(o.statuses.size(), fg::kMaxStatusesPerMessage + 1);
  EXPECT_NE(status_text(o.statuses.back()).find("and 1992 more error(s)"), std::string::npos);
  const std::string long_op = R"({"op":")" + std::string(10000, 'x') + R"("})";
  const auto l = s.handle(long_op, false);
  ASSERT_EQ(l.statuses.size(), 1u);
  EXPECT_LT(l.statuses[0].size(), 300u);
}

// --- over sockets ------------------------------------------------------------------------------

// A WebSocket client: a handshake with the headers given, masked frames out, frames in.
class Ws {
 public:
  Ws(std::uint16_t port, const std::string& path, const std::string& headers)
      : fd_(test::connect_to(port)) {
    if (fd_ < 0) return;
    test::send_all(fd_, "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1:" + std::to_string(port) +
                            "\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                            "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
                            "Sec-WebSocket-Version: 13\r\n" +
                            headers + "\r\n");
    std::string c;
    while (response_.find("\r\n\r\n") == std::string::npos && test::recv_exact(fd_, c, 1)) {
      response_ += c;
    }
  }
  ~Ws() {
    if (fd_ >= 0) ::close(fd_);
  }
  Ws(const Ws&) = delete;
  Ws& operator=(const Ws&) = delete;
  bool open() const { return response_.find(" 101 ") != std::string::npos; }
  const std::string& response() const { return response_; }
  std::pair<int, std::string> frame() { return test::read_frame(fd_); }
  // The next text frame (skipping binary ones), or "" on a close or an error.
  std::string text() {
    while (true) {
      const auto f = frame();
      if (f.first == 1) return f.second;
      if (f.first != 2) return "";
    }
  }
  void send_text(const std::string& s) {
    std::string f = "\x81";
    if (s.size() < 126) {
      f += static_cast<char>(0x80 | s.size());
    } else if (s.size() < 65536) {
      f += static_cast<char>(0x80 | 126);
      for (int i = 1; i >= 0; --i) f += static_cast<char>((s.size() >> (8 * i)) & 0xff);
    } else {
      f += static_cast<char>(0x80 | 127);
      for (int i = 7; i >= 0; --i) f += static_cast<char>((s.size() >> (8 * i)) & 0xff);
    }
    f += std::string(4, '\0');  // an all-zero mask keeps the payload as it is
    test::send_all(fd_, f + s);
  }
  void shutdown() { ::shutdown(fd_, SHUT_RDWR); }

 private:
  int fd_;
  std::string response_;
};

// The close code of a close frame's payload.
int close_code(const std::string& payload) {
  if (payload.size() < 2) return -1;
  return (static_cast<unsigned char>(payload[0]) << 8) | static_cast<unsigned char>(payload[1]);
}

const std::string kFox = std::string("Sec-WebSocket-Protocol: ") + fg::kSubprotocol + "\r\n";

std::vector<fg::Channel> channels() {
  return {{"vehicle/state", "cdr", "uav::msg::VehicleState", "module uav {};", "omgidl", false},
          {"world/octomap", "cdr", "uav::msg::OctomapMsg", "module uav {};", "omgidl", true}};
}

TEST(PageServer, RefusesPagesOfOtherOriginsUnlessAllowed) {
  Limits limits;
  limits.allowed_origins = {"https://allowed.example"};
  Server server(
      "x", 0, [] { return std::string("{}"); }, limits);
  EXPECT_NE(Ws(server.port(), "/ws", "Origin: https://evil.example\r\n").response().find("403"),
            std::string::npos);
  EXPECT_NE(Ws(server.port(), "/ws", "Origin: null\r\n").response().find("403"), std::string::npos);
  EXPECT_TRUE(Ws(server.port(), "/ws", "Origin: http://127.0.0.1:8765\r\n").open());
  EXPECT_TRUE(Ws(server.port(), "/ws", "Origin: https://allowed.example\r\n").open());
  EXPECT_TRUE(Ws(server.port(), "/ws", "").open());
  // Without --allow-origin only loopback pages.
  Server strict("x", 0, nullptr);
  EXPECT_NE(Ws(strict.port(), "/ws", "Origin: https://allowed.example\r\n").response().find("403"),
            std::string::npos);
}

TEST(PageServer, SixteenClientsAtOnceTheNextIsRefusedUntilOneLeaves) {
  EXPECT_EQ(kMaxClients, 16u);
  Server server("x", 0, [] { return std::string("{}"); });
  std::vector<std::unique_ptr<Ws>> clients;
  for (std::size_t i = 0; i < kMaxClients; ++i) {
    clients.push_back(std::make_unique<Ws>(server.port(), "/ws", ""));
    ASSERT_TRUE(clients.back()->open()) << i << ": " << clients.back()->response();
  }
  const Ws extra(server.port(), "/ws", "");
  EXPECT_NE(extra.response().find("503"), std::string::npos) << extra.response();
  EXPECT_EQ(server.clients(), kMaxClients);
  clients.pop_back();  // gone without a close handshake
  wait_until([&] { return server.clients() < kMaxClients; });
  EXPECT_TRUE(Ws(server.port(), "/ws", "").open());
}

TEST(PageServer, AClientMessageOver64KiBClosesItsConnection) {
  Server server("x", 0, [] { return std::string("{}"); });
  Ws c(server.port(), "/ws", "");
  ASSERT_TRUE(c.open());
  EXPECT_EQ(c.text(), "{}");
  c.send_text(std::string(kMaxMessageBytes + 1, 'x'));
  const auto f = c.frame();
  EXPECT_EQ(f.first, 8);
  EXPECT_EQ(close_code(f.second), 1009);  // message too big
}

TEST(FoxgloveServer, ADeepMessageIsAnsweredAndTheServerServesOn) {
  fg::Server server(channels(), "127.0.0.1", 0, "uav_viewer");
  Ws c(server.port(), "/", kFox);
  ASSERT_TRUE(c.open()) << c.response();
  c.text();  // serverInfo
  c.text();  // advertise
  c.send_text(deep_subscribe(30000));
  EXPECT_NE(status_text(c.text()).find("nested deeper than 64"), std::string::npos);
  c.send_text(R"({"op":"subscribe","subscriptions":[{"id":3,"channelId":1}]})");
  wait_until([&] { return server.wanted(1); });
  server.publish(1, 5, "after");
  const auto m = c.frame();
  EXPECT_EQ(m.first, 2);
  EXPECT_EQ(m.second.substr(13), "after");
  // A second client is served as well.
  Ws other(server.port(), "/", kFox);
  EXPECT_TRUE(other.open());
}

TEST(FoxgloveServer, OriginsCapAndSizeAreEnforced) {
  fg::Server server(channels(), "127.0.0.1", 0, "uav_viewer");
  EXPECT_NE(
      Ws(server.port(), "/", kFox + "Origin: https://evil.example\r\n").response().find("403"),
      std::string::npos);
  EXPECT_TRUE(Ws(server.port(), "/", kFox + "Origin: http://localhost:3000\r\n").open());
  wait_until([&] { return server.clients() == 0; });
  std::vector<std::unique_ptr<Ws>> clients;
  for (std::size_t i = 0; i < kMaxClients; ++i) {
    clients.push_back(std::make_unique<Ws>(server.port(), "/", kFox));
    ASSERT_TRUE(clients.back()->open()) << i << ": " << clients.back()->response();
  }
  const Ws extra(server.port(), "/", kFox);
  EXPECT_NE(extra.response().find("503"), std::string::npos) << extra.response();
  // Too large a message: closed with 1009.
  Ws& c = *clients.front();
  c.text();
  c.text();
  c.send_text(std::string(kMaxMessageBytes + 1, ' '));
  std::pair<int, std::string> f;
  do {
    f = c.frame();
  } while (f.first == 1 || f.first == 2);
  EXPECT_EQ(f.first, 8);
  EXPECT_EQ(close_code(f.second), 1009);
  c.shutdown();
  wait_until([&] { return server.clients() < kMaxClients; });
  EXPECT_TRUE(Ws(server.port(), "/", kFox).open());
}

TEST(FoxgloveServer, AClientThatDoesNotReadLosesTheOldestMessagesNotTheNewest) {
  Limits limits = fg::default_limits();
  limits.max_queue_bytes = 2u << 20;
  fg::Server server(channels(), "127.0.0.1", 0, "uav_viewer", {}, limits);
  Ws c(server.port(), "/", kFox);
  ASSERT_TRUE(c.open());
  c.text();
  c.text();
  c.send_text(R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})");
  wait_until([&] { return server.wanted(1); });
  // 64 MiB while the client reads nothing: far more than its queue, its socket and the
  // kernel's buffers hold.
  constexpr int kMessages = 128;
  for (int i = 0; i < kMessages; ++i) {
    std::string payload(512 * 1024, 'p');
    payload.replace(0, 8, std::to_string(10000000 + i));
    server.publish(1, static_cast<std::uint64_t>(i), std::move(payload));
  }
  wait_until([&] { return server.skipped() > 0; });
  EXPECT_GT(server.skipped(), 0u);
  // What arrives is in order, with a gap, and ends with the newest.
  std::vector<std::uint64_t> times;
  bool warned = false;
  while (times.empty() || times.back() != kMessages - 1) {
    const auto f = c.frame();
    ASSERT_TRUE(f.first == 1 || f.first == 2) << "got " << f.first << " after " << times.size();
    if (f.first == 1) {
      warned = warned || status_text(f.second).find("skipped") != std::string::npos;
      continue;
    }
    std::uint64_t t = 0;
    for (int i = 7; i >= 0; --i) t = (t << 8) | static_cast<unsigned char>(f.second[5 + i]);
    if (!times.empty()) {
      EXPECT_GT(t, times.back());
    }
    times.push_back(t);
  }
  EXPECT_LT(times.size(), static_cast<std::size_t>(kMessages));
  EXPECT_EQ(times.size() + server.skipped(), static_cast<std::size_t>(kMessages));
  EXPECT_TRUE(warned);
}

}  // namespace
}  // namespace uav::viewer
