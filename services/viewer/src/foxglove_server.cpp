#include "foxglove_server.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>
#include <utility>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "viewer.hpp"
#include "ws_listen.hpp"

namespace uav::viewer::foxglove {

using nlohmann::json;

namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
using Clock = std::chrono::steady_clock;

// A client further behind than this skips messages until it catches up: a Foxglove subscribed
// to every topic of a lockstep run (thousands of ticks a second) must not grow the viewer's
// memory without bound. Larger than the page's limit: one map alone may be 4 MiB.
constexpr std::size_t kMaxBacklogBytes = 16u << 20;
constexpr auto kSkipWarningPeriod = std::chrono::seconds(5);

enum class Level { kInfo = 0, kWarning = 1, kError = 2 };

void put_le(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

}  // namespace

std::string message_frame(std::uint32_t subscription, std::uint64_t log_time_ns,
                          std::string_view payload) {
  std::string f;
  f.reserve(13 + payload.size());
  f.push_back('\x01');
  put_le(f, subscription, 4);
  put_le(f, log_time_ns, 8);
  f.append(payload.data(), payload.size());
  return f;
}

std::string time_frame(std::uint64_t time_ns) {
  std::string f;
  f.push_back('\x02');
  put_le(f, time_ns, 8);
  return f;
}

struct Server::Impl {
  struct Kept {
    std::string key;
    std::uint64_t log_time_ns = 0;
    std::shared_ptr<const std::string> payload;
  };
  struct Client {
    std::map<std::uint32_t, std::uint32_t> subscriptions;  // subscription id -> channel id
    std::uint64_t skipped = 0, reported = 0;
    std::optional<Clock::time_point> warned;
  };

  explicit Impl(std::size_t n_channels)
      : subscribers(new std::atomic<int>[n_channels + 1]), latched(n_channels + 1) {
    for (std::size_t i = 0; i <= n_channels; ++i) subscribers[i] = 0;
  }

  WsServer ws;
  std::string address;
  bool any_address = false;
  std::string server_info, advertise;
  std::size_t n_channels = 0;
  // Per channel id (0 unused): subscriptions of every client. Written on the I/O thread, read by
  // wanted() from any.
  std::unique_ptr<std::atomic<int>[]> subscribers;
  // Touched only on the I/O thread.
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;
  std::vector<std::vector<Kept>> latched;  // per channel id
  std::optional<std::uint64_t> time_ns;
  std::atomic<std::size_t> count{0};
  std::atomic<std::uint64_t> skipped{0};
  std::thread thread;
  std::future<void> done;
  std::mutex stop_mutex;
  bool stopped = false;

  bool host_allowed(const std::string& host_header) const {
    if (any_address || loopback_host(host_header)) return true;
    const std::string host = host_name(host_header);
    return host == address || host == "[" + address + "]";
  }

  void send_text(const Hdl& hdl, const std::string& text) {
    websocketpp::lib::error_code ec;
    ws.send(hdl, text, websocketpp::frame::opcode::text, ec);
  }

  void status(const Hdl& hdl, Level level, const std::string& message) {
    send_text(hdl,
              dump({{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}}));
  }

  // A message to one subscription, unless its client is too far behind.
  void deliver(const Hdl& hdl, Client& client, std::uint32_t subscription, std::uint64_t t,
               const std::string& payload) {
    websocketpp::lib::error_code ec;
    WsServer::connection_ptr con = ws.get_con_from_hdl(hdl, ec);
    if (ec || con->get_state() != websocketpp::session::state::open) return;
    if (con->get_buffered_amount() > kMaxBacklogBytes) {
      ++client.skipped;
      ++skipped;
      const Clock::time_point now = Clock::now();
      if (!client.warned || now - *client.warned >= kSkipWarningPeriod) {
        client.warned = now;
        status(hdl, Level::kWarning,
               "uav_viewer skipped " + std::to_string(client.skipped - client.reported) +
                   " message(s): this connection reads slower than the run writes (a lockstep "
                   "run goes many times faster than real time); subscribe to fewer topics");
        client.reported = client.skipped;
      }
      return;
    }
    con->send(message_frame(subscription, t, payload), websocketpp::frame::opcode::binary);
  }

  void on_subscribe(const Hdl& hdl, Client& client, const json& j) {
    const auto it = j.find("subscriptions");
    if (it == j.end() || !it->is_array()) {
      status(hdl, Level::kError, "subscribe: 'subscriptions' must be a list of {id, channelId}");
      return;
    }
    for (const json& s : *it) {
      const auto id = s.is_object() ? s.find("id") : s.end();
      const auto ch = s.is_object() ? s.find("channelId") : s.end();
      if (!s.is_object() || id == s.end() || ch == s.end() || !id->is_number_unsigned() ||
          !ch->is_number_unsigned() || id->get<std::uint64_t>() > UINT32_MAX) {
        status(
            hdl, Level::kError,
            "subscribe: each subscription needs an unsigned 32-bit id and a channelId: " + dump(s));
        continue;
      }
      const auto sub = id->get<std::uint32_t>();
      const std::uint64_t channel = ch->get<std::uint64_t>();
      if (channel == 0 || channel > n_channels) {
        status(hdl, Level::kError, "subscribe: no channel " + std::to_string(channel));
        continue;
      }
      if (!client.subscriptions.emplace(sub, static_cast<std::uint32_t>(channel)).second) {
        status(hdl, Level::kError,
               "subscribe: subscription id " + std::to_string(sub) + " is already in use");
        continue;
      }
      ++subscribers[channel];
      for (const Kept& k : latched[channel]) deliver(hdl, client, sub, k.log_time_ns, *k.payload);
    }
  }

  void on_unsubscribe(const Hdl& hdl, Client& client, const json& j) {
    const auto it = j.find("subscriptionIds");
    if (it == j.end() || !it->is_array()) {
      status(hdl, Level::kError, "unsubscribe: 'subscriptionIds' must be a list of ids");
      return;
    }
    for (const json& id : *it) {
      const auto found = id.is_number_unsigned()
                             ? client.subscriptions.find(id.get<std::uint32_t>())
                             : client.subscriptions.end();
      if (found == client.subscriptions.end()) {
        status(hdl, Level::kWarning, "unsubscribe: no subscription " + dump(id));
        continue;
      }
      --subscribers[found->second];
      client.subscriptions.erase(found);
    }
  }

  void on_message(const Hdl& hdl, const WsServer::message_ptr& msg) {
    const auto it = clients.find(hdl);
    if (it == clients.end()) return;
    Client& client = it->second;
    if (msg->get_opcode() != websocketpp::frame::opcode::text) {
      status(hdl, Level::kError,
             "binary client messages are not supported: this server takes no client publishing "
             "nor service calls");
      return;
    }
    const json j = json::parse(msg->get_payload(), nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
      status(hdl, Level::kError, "not a JSON object with a string 'op'");
      return;
    }
    const std::string op = j["op"].get<std::string>();
    if (op == "subscribe") {
      on_subscribe(hdl, client, j);
    } else if (op == "unsubscribe") {
      on_unsubscribe(hdl, client, j);
    } else {
      status(hdl, Level::kError,
             "operation '" + op +
                 "' is not supported: this server has the capability 'time' "
                 "only (subscribe and unsubscribe)");
    }
  }

  void forget(const Hdl& hdl) {
    const auto it = clients.find(hdl);
    if (it == clients.end()) return;
    for (const auto& [sub, channel] : it->second.subscriptions) --subscribers[channel];
    clients.erase(it);
    count = clients.size();
  }
};

Server::Server(std::vector<Channel> channels, const std::string& address, std::uint16_t port,
               std::string name, std::map<std::string, std::string> metadata)
    : channels_(std::move(channels)), impl_(std::make_unique<Impl>(channels_.size())) {
  Impl& d = *impl_;
  d.n_channels = channels_.size();
  d.address = host_name(address);
  websocketpp::lib::asio::error_code aec;
  const auto ip = websocketpp::lib::asio::ip::make_address(address, aec);
  if (aec) {
    throw std::runtime_error("'" + address + "' is not an IPv4 or IPv6 address: " + aec.message());
  }
  d.any_address = ip.is_unspecified();

  json info = {{"op", "serverInfo"},
               {"name", std::move(name)},
               {"capabilities", {"time"}},
               {"supportedEncodings", json::array()},
               {"metadata", json::object()},
               {"sessionId", std::to_string(std::chrono::system_clock::now().time_since_epoch() /
                                            std::chrono::nanoseconds(1))}};
  for (auto& [k, v] : metadata) info["metadata"][k] = v;
  d.server_info = dump(info);
  json list = json::array();
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    const Channel& c = channels_[i];
    list.push_back({{"id", i + 1},
                    {"topic", c.topic},
                    {"encoding", c.encoding},
                    {"schemaName", c.schema_name},
                    {"schema", c.schema},
                    {"schemaEncoding", c.schema_encoding}});
  }
  d.advertise = dump({{"op", "advertise"}, {"channels", std::move(list)}});

  d.ws.clear_access_channels(websocketpp::log::alevel::all);
  d.ws.clear_error_channels(websocketpp::log::elevel::all);
  d.ws.init_asio();
  d.ws.set_reuse_addr(true);

  // A plain HTTP request (a browser, curl) learns what this port is.
  d.ws.set_http_handler([&d, this](Hdl hdl) {
    WsServer::connection_ptr con = d.ws.get_con_from_hdl(hdl);
    con->append_header("Content-Type", "text/plain; charset=utf-8");
    if (!d.host_allowed(con->get_request_header("Host"))) {
      con->set_status(websocketpp::http::status_code::forbidden);
      con->set_body("loopback only\n");
      return;
    }
    con->set_status(websocketpp::http::status_code::upgrade_required);
    con->set_body("uav_viewer: a Foxglove WebSocket server (subprotocol " +
                  std::string(kSubprotocol) + ", " + std::to_string(channels_.size()) +
                  " channels): in Foxglove, open a connection to ws://" +
                  con->get_request_header("Host") + "\n");
  });
  d.ws.set_validate_handler([&d](Hdl hdl) {
    WsServer::connection_ptr con = d.ws.get_con_from_hdl(hdl);
    if (!d.host_allowed(con->get_request_header("Host"))) {
      con->set_status(websocketpp::http::status_code::forbidden);
      con->set_body("loopback only\n");
      return false;
    }
    const auto& asked = con->get_requested_subprotocols();
    if (std::find(asked.begin(), asked.end(), kSubprotocol) == asked.end()) {
      con->set_status(websocketpp::http::status_code::bad_request);
      con->set_body(std::string("this is a Foxglove WebSocket server: ask for the subprotocol ") +
                    kSubprotocol + "\n");
      return false;
    }
    websocketpp::lib::error_code ec;
    con->select_subprotocol(kSubprotocol, ec);
    return !ec;
  });
  d.ws.set_open_handler([&d](Hdl hdl) {
    d.clients.emplace(hdl, Impl::Client{});
    d.count = d.clients.size();
    d.send_text(hdl, d.server_info);
    d.send_text(hdl, d.advertise);
    if (d.time_ns) {
      websocketpp::lib::error_code ec;
      d.ws.send(hdl, time_frame(*d.time_ns), websocketpp::frame::opcode::binary, ec);
    }
  });
  d.ws.set_message_handler(
      [&d](Hdl hdl, const WsServer::message_ptr& msg) { d.on_message(hdl, msg); });
  d.ws.set_close_handler([&d](Hdl hdl) { d.forget(hdl); });
  d.ws.set_fail_handler([&d](Hdl hdl) { d.forget(hdl); });

  port_ = listen_and_run(d.ws, ip, port, d.done, d.thread);
}

Server::~Server() { stop(); }

std::optional<std::uint32_t> Server::channel_id(std::string_view topic) const {
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    if (channels_[i].topic == topic) return static_cast<std::uint32_t>(i + 1);
  }
  return std::nullopt;
}

std::size_t Server::clients() const { return impl_->count.load(); }

bool Server::wanted(std::uint32_t channel) const {
  return channel >= 1 && channel <= channels_.size() && impl_->subscribers[channel].load() > 0;
}

void Server::publish(std::uint32_t channel, std::uint64_t log_time_ns, std::string payload,
                     const std::string& latch_key) {
  if (channel == 0 || channel > channels_.size()) {
    throw std::out_of_range("foxglove::Server::publish: no channel " + std::to_string(channel));
  }
  Impl& d = *impl_;
  const bool latched = channels_[channel - 1].latched;
  if (!latched && !wanted(channel)) return;
  auto shared = std::make_shared<const std::string>(std::move(payload));
  websocketpp::lib::asio::post(
      d.ws.get_io_service(), [&d, channel, log_time_ns, shared, latched, key = latch_key] {
        if (latched) {
          auto& kept = d.latched[channel];
          const auto it = std::find_if(kept.begin(), kept.end(),
                                       [&](const Impl::Kept& k) { return k.key == key; });
          if (it != kept.end()) {
            it->log_time_ns = log_time_ns;
            it->payload = shared;
          } else {
            kept.push_back({key, log_time_ns, shared});
          }
        }
        for (auto& [hdl, client] : d.clients) {
          for (const auto& [sub, ch] : client.subscriptions) {
            if (ch == channel) d.deliver(hdl, client, sub, log_time_ns, *shared);
          }
        }
      });
}

void Server::publish_time(std::uint64_t time_ns) {
  Impl& d = *impl_;
  websocketpp::lib::asio::post(d.ws.get_io_service(), [&d, time_ns] {
    d.time_ns = time_ns;
    const std::string frame = time_frame(time_ns);
    for (const auto& entry : d.clients) {
      websocketpp::lib::error_code ec;
      d.ws.send(entry.first, frame, websocketpp::frame::opcode::binary, ec);
    }
  });
}

std::uint64_t Server::skipped() const { return impl_->skipped.load(); }

void Server::stop() {
  Impl& d = *impl_;
  std::lock_guard<std::mutex> lock(d.stop_mutex);
  if (d.stopped) return;
  d.stopped = true;
  close_and_join(
      d.ws,
      [&d](const auto& close) {
        for (const auto& entry : d.clients) close(entry.first);
      },
      d.done, d.thread);
}

}  // namespace uav::viewer::foxglove
