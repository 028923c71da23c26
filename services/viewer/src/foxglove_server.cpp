#include "foxglove_server.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <future>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <thread>
#include <utility>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "client_limits.hpp"
#include "foxglove_session.hpp"
#include "viewer.hpp"
#include "ws_listen.hpp"

namespace uav::viewer::foxglove {

using nlohmann::json;

namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
using Clock = std::chrono::steady_clock;

// A client whose queue overflowed is told so by a status warning, at most this often.
constexpr auto kSkipWarningPeriod = std::chrono::seconds(5);

void put_le(std::string& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

}  // namespace

Limits default_limits() {
  Limits l;
  l.max_queue_bytes = kFoxgloveQueueBytes;
  return l;
}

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
    Client(std::size_t n_channels, const Limits& limits)
        : session(n_channels, limits), queue(limits.max_queue_bytes, limits.max_queue_messages) {}
    Session session;
    SendQueue queue;
    std::uint64_t skipped = 0, reported = 0;
    std::optional<Clock::time_point> warned;
  };

  Impl(std::size_t n_channels, Limits l)
      : limits(std::move(l)),
        subscribers(new std::atomic<int>[n_channels + 1]),
        latched(n_channels + 1) {
    for (std::size_t i = 0; i <= n_channels; ++i) subscribers[i] = 0;
  }

  WsServer ws;
  const Limits limits;
  std::string address;
  bool any_address = false;
  std::string server_info, advertise;
  bool announced_client = false;  // "foxglove: a client connected" printed (the I/O thread's)
  std::size_t n_channels = 0;
  // Per channel id (0 unused): subscriptions of every client. Written on the I/O thread, read by
  // wanted() from any.
  std::unique_ptr<std::atomic<int>[]> subscribers;
  // Touched only on the I/O thread. Admitted: handshakes accepted (open or opening), at most
  // limits.max_clients.
  std::set<Hdl, std::owner_less<Hdl>> admitted;
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;
  std::vector<std::vector<Kept>> latched;  // per channel id
  std::optional<std::uint64_t> time_ns;
  std::optional<QueuePump<WsServer>> pump;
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

  // Into the client's queue, then as much as its socket takes. A client whose queue overflowed
  // is warned, at most every kSkipWarningPeriod: straight to its socket (a few hundred bytes),
  // as the queue would drop the warning first.
  void enqueue(const Hdl& hdl, Client& client, SendQueue::Message m) {
    const std::size_t dropped = client.queue.push(std::move(m));
    if (dropped > 0) {
      client.skipped += dropped;
      skipped += dropped;
      const Clock::time_point now = Clock::now();
      if (!client.warned || now - *client.warned >= kSkipWarningPeriod) {
        client.warned = now;
        websocketpp::lib::error_code ec;
        ws.send(
            hdl,
            status_json(Level::kWarning,
                        "uav_viewer skipped " + std::to_string(client.skipped - client.reported) +
                            " message(s): this connection reads slower than the run writes "
                            "(a lockstep run goes many times faster than real time); "
                            "subscribe to fewer topics"),
            websocketpp::frame::opcode::text, ec);
        client.reported = client.skipped;
      }
    }
    pump->drain(hdl, client.queue);
  }

  void send_text(const Hdl& hdl, Client& client, const std::string& text) {
    SendQueue::Message m;
    m.body = std::make_shared<const std::string>(text);
    enqueue(hdl, client, std::move(m));
  }

  // A message to one subscription; a latched channel's replaces the one of the same key still
  // queued.
  void deliver(const Hdl& hdl, Client& client, std::uint32_t subscription, std::uint64_t t,
               const std::shared_ptr<const std::string>& payload, const std::string* latch_key) {
    SendQueue::Message m;
    m.head = message_frame(subscription, t, {});
    m.body = payload;
    m.binary = true;
    if (latch_key) m.key = std::to_string(subscription) + "/" + *latch_key;
    enqueue(hdl, client, std::move(m));
  }

  void on_message(const Hdl& hdl, const WsServer::message_ptr& msg) {
    const auto it = clients.find(hdl);
    if (it == clients.end()) return;
    Client& client = it->second;
    const Session::Outcome o = client.session.handle(
        msg->get_payload(), msg->get_opcode() != websocketpp::frame::opcode::text);
    for (const std::uint32_t channel : o.unsubscribed) --subscribers[channel];
    for (const std::string& status : o.statuses) send_text(hdl, client, status);
    for (const auto& [sub, channel] : o.subscribed) {
      ++subscribers[channel];
      for (const Kept& k : latched[channel]) {
        deliver(hdl, client, sub, k.log_time_ns, k.payload, &k.key);
      }
    }
  }

  void forget(const Hdl& hdl) {
    admitted.erase(hdl);
    const auto it = clients.find(hdl);
    if (it == clients.end()) return;
    for (const auto& [sub, channel] : it->second.session.subscriptions()) --subscribers[channel];
    clients.erase(it);
    count = clients.size();
    pump->release_memory_soon();
  }
};

Server::Server(std::vector<Channel> channels, const std::string& address, std::uint16_t port,
               std::string name, std::map<std::string, std::string> metadata, Limits limits)
    : channels_(std::move(channels)),
      impl_(std::make_unique<Impl>(channels_.size(), std::move(limits))) {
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
  d.ws.set_max_message_size(d.limits.max_message_bytes);
  d.ws.set_max_http_body_size(d.limits.max_message_bytes);
  d.pump.emplace(d.ws, d.limits.socket_watermark, [&d] {
    for (auto& [hdl, client] : d.clients) d.pump->drain(hdl, client.queue);
  });

  // A plain HTTP request (a browser, curl) learns what this port is.
  d.ws.set_http_handler([&d, this](Hdl hdl) {
    WsServer::connection_ptr con = d.ws.get_con_from_hdl(hdl);
    con->append_header("Content-Type", "text/plain; charset=utf-8");
    if (!d.host_allowed(con->get_request_header("Host"))) {
      con->set_status(websocketpp::http::status_code::forbidden);
      con->set_body("loopback only\n");
      return;
    }
    if (!origin_allowed(con->get_request_header("Origin"), d.limits.allowed_origins)) {
      refuse_origin(*con);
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
    if (!origin_allowed(con->get_request_header("Origin"), d.limits.allowed_origins)) {
      refuse_origin(*con);
      return false;
    }
    const auto& asked = con->get_requested_subprotocols();
    if (std::find(asked.begin(), asked.end(), kSubprotocol) == asked.end()) {
      con->set_status(websocketpp::http::status_code::bad_request);
      con->set_body(std::string("this is a Foxglove WebSocket server: ask for the subprotocol ") +
                    kSubprotocol + "\n");
      return false;
    }
    if (d.admitted.size() >= d.limits.max_clients) {
      refuse_full(*con, d.limits.max_clients);
      return false;
    }
    websocketpp::lib::error_code ec;
    con->select_subprotocol(kSubprotocol, ec);
    if (ec) return false;
    d.admitted.insert(hdl);
    return true;
  });
  d.ws.set_open_handler([&d](Hdl hdl) {
    Impl::Client& client =
        d.clients.emplace(hdl, Impl::Client(d.n_channels, d.limits)).first->second;
    d.count = d.clients.size();
    if (!d.announced_client) {
      // For the launcher's --wait-for-client (and people): the first client is in.
      d.announced_client = true;
      std::cout << "foxglove: a client connected" << std::endl;
    }
    d.send_text(hdl, client, d.server_info);
    d.send_text(hdl, client, d.advertise);
    if (d.time_ns) {
      SendQueue::Message m;
      m.body = std::make_shared<const std::string>(time_frame(*d.time_ns));
      m.binary = true;
      m.key = "time";
      d.enqueue(hdl, client, std::move(m));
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
          for (const auto& [sub, ch] : client.session.subscriptions()) {
            if (ch == channel)
              d.deliver(hdl, client, sub, log_time_ns, shared, latched ? &key : nullptr);
          }
        }
      });
}

void Server::publish_time(std::uint64_t time_ns) {
  Impl& d = *impl_;
  websocketpp::lib::asio::post(d.ws.get_io_service(), [&d, time_ns] {
    d.time_ns = time_ns;
    const auto frame = std::make_shared<const std::string>(time_frame(time_ns));
    for (auto& [hdl, client] : d.clients) {
      // Only the newest time waits for a slow client.
      SendQueue::Message m;
      m.body = frame;
      m.binary = true;
      m.key = "time";
      d.enqueue(hdl, client, std::move(m));
    }
  });
}

std::uint64_t Server::skipped() const { return impl_->skipped.load(); }

void Server::stop() {
  Impl& d = *impl_;
  std::lock_guard<std::mutex> lock(d.stop_mutex);
  if (d.stopped) return;
  d.stopped = true;
  websocketpp::lib::asio::post(d.ws.get_io_service(), [&d] { d.pump->stop(); });
  close_and_join(
      d.ws,
      [&d](const auto& close) {
        for (const auto& entry : d.clients) close(entry.first);
      },
      d.done, d.thread);
}

}  // namespace uav::viewer::foxglove
