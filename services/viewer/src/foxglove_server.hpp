// A Foxglove WebSocket server (protocol foxglove.websocket.v1), without DDS: Foxglove connects to
// ws://ADDRESS:PORT, learns the channels from `advertise`, subscribes to some and receives their
// messages as binary `messageData` frames, with the simulation clock as `time` messages.
//
// What the server sends: serverInfo (capability "time"), advertise (every channel, once, on
// connecting), messageData (opcode 0x01, u32 subscription id, u64 log time [ns], payload; all
// little-endian), time (opcode 0x02, u64 [ns]) and status (an error in what the client sent, or a
// warning that messages were skipped). What it takes: subscribe and unsubscribe; anything else is
// answered with a status error (no client publishing, parameters or services).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "client_limits.hpp"

namespace uav::viewer::foxglove {

inline constexpr const char* kSubprotocol = "foxglove.websocket.v1";

struct Channel {
  std::string topic;
  std::string encoding;         // of the messages: "cdr", "json"
  std::string schema_name;      // e.g. "uav::msg::VehicleState", "foxglove.SceneUpdate"
  std::string schema;           // the schema's text
  std::string schema_encoding;  // "omgidl", "jsonschema"
  // Latched: the server keeps the newest message of each latch key (publish()) and hands them to
  // a new subscription first, as a transient-local DDS reader gets the map of a run it joins late.
  bool latched = false;
};

// The limits of client_limits.hpp, with the queue of kFoxgloveQueueBytes per client.
Limits default_limits();

// Every method is thread-safe; the server runs its own I/O thread.
class Server {
 public:
  // Channel ids are 1, 2, ... in the order of `channels`. Listens on `address` (an IPv4 or IPv6
  // literal) and `port` (0: a free one). A client whose Host header names neither a loopback name
  // nor `address` is refused (a page elsewhere resolving its own name to 127.0.0.1, DNS
  // rebinding), unless `address` is the any-address; so is a page whose Origin is not a
  // loopback one nor in limits.allowed_origins (403), and a client past limits.max_clients
  // (503). A message larger than limits.max_message_bytes closes its connection (1009); one
  // nested deeper than limits.max_json_depth, or a subscription past limits.max_subscriptions,
  // is answered with a status error. `metadata` goes into serverInfo. Throws
  // std::runtime_error when the address is not one or the port cannot be bound.
  Server(std::vector<Channel> channels, const std::string& address, std::uint16_t port,
         std::string name, std::map<std::string, std::string> metadata = {},
         Limits limits = default_limits());
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  std::uint16_t port() const { return port_; }
  const std::vector<Channel>& channels() const { return channels_; }
  // The id of the channel of `topic`, if there is one.
  std::optional<std::uint32_t> channel_id(std::string_view topic) const;
  std::size_t clients() const;
  // True while some client subscribes to the channel: a caller can skip encoding a message nobody
  // takes. (A latched channel's messages are kept even then: publish them anyway.)
  bool wanted(std::uint32_t channel) const;
  // Sends `payload` to every subscription of `channel`, stamped `log_time_ns`; on a latched
  // channel it also replaces the kept message of `latch_key`. The message waits in each
  // client's queue (one copy of the payload for all) until its socket takes it; a queue past
  // limits.max_queue_bytes or max_queue_messages drops its oldest messages (counted; the client
  // is told by a status warning, at most every 5 s), and on a latched channel a newer message
  // of the same latch key replaces the one still queued.
  void publish(std::uint32_t channel, std::uint64_t log_time_ns, std::string payload,
               const std::string& latch_key = {});
  // The current time of the run (the simulation clock) to every client, and to each new one.
  void publish_time(std::uint64_t time_ns);
  // Messages dropped so far because their client was too far behind.
  std::uint64_t skipped() const;
  // Closes every client (going away), stops listening and joins the I/O thread.
  void stop();

 private:
  struct Impl;
  std::vector<Channel> channels_;
  std::unique_ptr<Impl> impl_;
  std::uint16_t port_ = 0;
};

// The messageData frame: opcode 0x01, u32 subscription id, u64 log time, payload.
std::string message_frame(std::uint32_t subscription, std::uint64_t log_time_ns,
                          std::string_view payload);
// The time frame: opcode 0x02, u64 time.
std::string time_frame(std::uint64_t time_ns);

}  // namespace uav::viewer::foxglove
