// Starting and stopping a websocketpp server of the viewer (the page's and the Foxglove one):
// listen on address:port (0: any free port), accept, and run its I/O loop on a thread of its
// own; then close every connection and join that thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <future>
#include <stdexcept>
#include <string>
#include <thread>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include "client_limits.hpp"

namespace uav::viewer {

// Returns the port it listens on; throws std::runtime_error naming the address and the cause.
// `done` is set when the loop ends; stop the server, then join `thread`.
template <typename WsServer>
std::uint16_t listen_and_run(WsServer& ws, const websocketpp::lib::asio::ip::address& ip,
                             std::uint16_t port, std::future<void>& done, std::thread& thread) {
  const std::string where = (ip.is_v6() ? "[" + ip.to_string() + "]" : ip.to_string()) + ":";
  websocketpp::lib::error_code ec;
  ws.listen(websocketpp::lib::asio::ip::tcp::endpoint(ip, port), ec);
  if (ec) {
    throw std::runtime_error("cannot listen on " + where + std::to_string(port) + ": " +
                             ec.message());
  }
  ws.start_accept(ec);
  if (ec) throw std::runtime_error("cannot accept on " + where + ": " + ec.message());
  websocketpp::lib::asio::error_code aec;
  const std::uint16_t bound = ws.get_local_endpoint(aec).port();
  if (aec) throw std::runtime_error("cannot read the listening port: " + aec.message());
  std::promise<void> finished;
  done = finished.get_future();
  thread = std::thread([&ws, finished = std::move(finished)]() mutable {
    try {
      ws.run();
    } catch (...) {
      // The I/O loop ends either way; the owner's stop() joins it.
    }
    finished.set_value();
  });
  return bound;
}

// Stops listening and closes every connection (for_each_connection(f) calls f on each handle) on
// the I/O thread, after what is already queued, so the last message goes out before the close.
// The loop returns once every close handshake is done; a client that does not answer within
// 2 s is cut. Then joins the thread.
template <typename WsServer, typename ForEachConnection>
void close_and_join(WsServer& ws, ForEachConnection for_each_connection, std::future<void>& done,
                    std::thread& thread) {
  websocketpp::lib::asio::post(ws.get_io_service(), [&ws, for_each_connection] {
    websocketpp::lib::error_code ec;
    ws.stop_listening(ec);
    for_each_connection([&](const websocketpp::connection_hdl& hdl) {
      ws.close(hdl, websocketpp::close::status::going_away, "viewer stopped", ec);
    });
  });
  if (done.wait_for(std::chrono::seconds(2)) != std::future_status::ready) ws.stop();
  if (thread.joinable()) thread.join();
}

// A handshake refused for its Origin (a page of another site): 403.
template <typename Connection>
void refuse_origin(Connection& con) {
  std::string origin = con.get_request_header("Origin");
  if (origin.size() > 100) origin = origin.substr(0, 97) + "...";
  con.set_status(websocketpp::http::status_code::forbidden);
  con.set_body("origin " + origin +
               " refused: pages of this machine's loopback only (uav_viewer --allow-origin " +
               "ORIGIN allows another)\n");
}

// A handshake refused because max_clients connections are open: 503.
template <typename Connection>
void refuse_full(Connection& con, std::size_t max_clients) {
  con.set_status(websocketpp::http::status_code::service_unavailable);
  con.set_body("at most " + std::to_string(max_clients) +
               " connections at once: close one first\n");
}

// Hands each client's queued messages to its connection while the connection holds less than
// `watermark` bytes unsent (plus one message); what stays is tried again every 5 ms, by a timer
// on the I/O thread armed only while something waits (websocketpp tells nobody when it has
// written). Used on the I/O thread only; `drain_all` drains every client.
template <typename WsServer>
class QueuePump {
 public:
  QueuePump(WsServer& ws, std::size_t watermark, std::function<void()> drain_all)
      : ws_(ws),
        watermark_(watermark),
        drain_all_(std::move(drain_all)),
        timer_(ws.get_io_service()),
        trim_timer_(ws.get_io_service()) {}

  void drain(const websocketpp::connection_hdl& hdl, SendQueue& queue) {
    if (queue.empty()) return;
    websocketpp::lib::error_code ec;
    const auto con = ws_.get_con_from_hdl(hdl, ec);
    if (ec || con->get_state() != websocketpp::session::state::open) return;
    while (!queue.empty() && con->get_buffered_amount() < watermark_) {
      const auto m = queue.pop();
      con->send(m->text(),
                m->binary ? websocketpp::frame::opcode::binary : websocketpp::frame::opcode::text);
    }
    if (!queue.empty()) arm();
  }
  // The heap's free memory back to the system, 1 s from now (once): a client that left still
  // holds its connection's buffers until websocketpp's last handler of it has run.
  void release_memory_soon() {
    if (trim_armed_ || stopped_) return;
    trim_armed_ = true;
    trim_timer_.expires_after(std::chrono::seconds(1));
    trim_timer_.async_wait([this](const websocketpp::lib::asio::error_code& ec) {
      trim_armed_ = false;
      if (!ec) release_memory();
    });
  }
  // No timer from now on (the I/O loop can end).
  void stop() {
    stopped_ = true;
    timer_.cancel();
    trim_timer_.cancel();
  }

 private:
  void arm() {
    if (armed_ || stopped_) return;
    armed_ = true;
    timer_.expires_after(std::chrono::milliseconds(5));
    timer_.async_wait([this](const websocketpp::lib::asio::error_code& ec) {
      armed_ = false;
      if (!ec && !stopped_) drain_all_();
    });
  }

  WsServer& ws_;
  std::size_t watermark_;
  std::function<void()> drain_all_;
  websocketpp::lib::asio::steady_timer timer_, trim_timer_;
  bool armed_ = false, trim_armed_ = false, stopped_ = false;
};

}  // namespace uav::viewer
