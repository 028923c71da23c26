// Starting a websocketpp server of the viewer (the page's and the Foxglove one): listen on
// address:port (0: any free port), accept, and run its I/O loop on a thread of its own.
#pragma once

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

}  // namespace uav::viewer
