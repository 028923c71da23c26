// Starting and stopping a websocketpp server of the viewer (the page's and the Foxglove one):
// listen on address:port (0: any free port), accept, and run its I/O loop on a thread of its
// own; then close every connection and join that thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <future>
#include <stdexcept>
#include <string>
#include <thread>
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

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

}  // namespace uav::viewer
