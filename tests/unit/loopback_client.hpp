// A blocking TCP client on loopback for the unit tests of our servers (the live view and the
// Foxglove WebSocket server): connect, send everything, receive an exact number of bytes.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

namespace uav::test {

// A socket connected to 127.0.0.1:port with a 5 s receive timeout, or -1.
inline int connect_to(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  timeval tv{5, 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// Sends all of s (or stops at the first error).
inline void send_all(int fd, const std::string& s) {
  std::size_t sent = 0;
  while (sent < s.size()) {
    const ssize_t n = ::send(fd, s.data() + sent, s.size() - sent, MSG_NOSIGNAL);
    if (n <= 0) return;
    sent += static_cast<std::size_t>(n);
  }
}

// Exactly n bytes into out; false on a timeout, an error or the peer closing first.
inline bool recv_exact(int fd, std::string& out, std::size_t n) {
  out.resize(n);
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::recv(fd, &out[got], n - got, 0);
    if (r <= 0) return false;
    got += static_cast<std::size_t>(r);
  }
  return true;
}

// One unmasked WebSocket frame from a server: {opcode, payload}; opcode -1 on a read error.
inline std::pair<int, std::string> read_frame(int fd) {
  std::string h;
  if (!recv_exact(fd, h, 2)) return {-1, ""};
  const int opcode = static_cast<unsigned char>(h[0]) & 0x0f;
  std::uint64_t len = static_cast<unsigned char>(h[1]) & 0x7f;
  std::string ext;
  if (len == 126 || len == 127) {
    if (!recv_exact(fd, ext, len == 126 ? 2 : 8)) return {-1, ""};
    len = 0;
    for (unsigned char b : ext) len = (len << 8) | b;
  }
  std::string payload;
  if (!recv_exact(fd, payload, static_cast<std::size_t>(len))) return {-1, ""};
  return {opcode, payload};
}

}  // namespace uav::test
