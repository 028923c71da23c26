// What a client of the viewer's servers (the page's and the Foxglove one) cannot push past: the
// size and the nesting of what it sends, where its page comes from (Origin), how many connect at
// once, how much waits for one that reads slowly (a queue per client that drops the oldest).
// Without sockets: the servers apply them, the unit tests and the fuzz target check them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

namespace uav::viewer {

// A client's message larger than this closes its connection (close code 1009, message too big),
// before the payload is read; an HTTP request body likewise (413). Foxglove's subscribe of every
// channel is under 2 kB.
inline constexpr std::size_t kMaxMessageBytes = 64 * 1024;
// JSON nested deeper than this (arrays and objects) is refused unparsed: nesting is what costs
// the stack (100000 levels in 200 kB crashed the viewer). Foxglove's messages nest 3 deep.
inline constexpr std::size_t kMaxJsonDepth = 64;
// Open WebSocket connections per server; one more is refused at the handshake (HTTP 503).
inline constexpr std::size_t kMaxClients = 16;
// Subscriptions per Foxglove connection (every channel of a run is about 30).
inline constexpr std::size_t kMaxSubscriptions = 1024;
// What waits for one client, per server: past either bound the oldest message is dropped. The
// page needs the newest state only; Foxglove's bound is larger as one map alone may be 4 MiB.
inline constexpr std::size_t kPageQueueBytes = 4u << 20;
inline constexpr std::size_t kFoxgloveQueueBytes = 16u << 20;
inline constexpr std::size_t kMaxQueuedMessages = 4096;
// What is handed to a connection's socket at once (written, not yet sent), plus one message: the
// rest waits in the client's queue, where it can be dropped.
inline constexpr std::size_t kSocketWatermark = 1u << 20;

struct Limits {
  std::size_t max_message_bytes = kMaxMessageBytes;
  std::size_t max_json_depth = kMaxJsonDepth;
  std::size_t max_clients = kMaxClients;
  std::size_t max_subscriptions = kMaxSubscriptions;
  std::size_t max_queue_bytes = kPageQueueBytes;
  std::size_t max_queue_messages = kMaxQueuedMessages;
  std::size_t socket_watermark = kSocketWatermark;
  // Origins allowed beside the loopback ones, e.g. "https://app.foxglove.dev" (exact, case
  // insensitive, without a path).
  std::vector<std::string> allowed_origins;
};

// True when the nesting of arrays and objects in `text` never exceeds `max_depth` (brackets in
// strings do not count). Reads the text once and allocates nothing; not a JSON validator.
bool json_depth_within(std::string_view text, std::size_t max_depth);

// True for an Origin of this machine's loopback: http or https, host 127.0.0.1, localhost or
// [::1], any port, no path.
bool loopback_origin(std::string_view origin);
// Whether a handshake with this Origin header is served: none (a client that is not a browser:
// Foxglove's desktop application, a script), a loopback one, or one of `allowed`. Anything else
// is a page of some other site that the browser would let reach the loopback. "null" (a local
// file, a sandboxed frame) is refused unless allowed.
bool origin_allowed(std::string_view origin, const std::vector<std::string>& allowed);

// Hands the heap's free memory back to the system (glibc keeps it otherwise: after 200 clients
// left, 2.96 GB stayed). Called a second after a client left (QueuePump::release_memory_soon).
void release_memory();

// What waits to be sent to one client. A message is a per-client head (a Foxglove frame's header)
// and a body shared by every client it goes to, so N clients behind on the same messages hold
// them once. Pushing past max_bytes or max_messages drops the oldest messages; the newest is
// always kept. A message with a key replaces the queued one of the same key (the newest sample
// of a latched channel is all a late reader needs; the page needs the newest state). Every
// operation is O(log n) amortised.
class SendQueue {
 public:
  struct Message {
    std::string head;
    std::shared_ptr<const std::string> body;
    bool binary = false;
    std::string key;
    std::size_t bytes() const { return head.size() + (body ? body->size() : 0); }
    std::string text() const { return body ? head + *body : head; }
  };

  SendQueue(std::size_t max_bytes, std::size_t max_messages)
      : max_bytes_(max_bytes), max_messages_(max_messages < 1 ? 1 : max_messages) {}

  // Appends `m`; returns how many messages it dropped (replaced or pushed out).
  std::size_t push(Message m);
  std::optional<Message> pop();
  bool empty() const { return live_ == 0; }
  std::size_t size() const { return live_; }
  std::size_t bytes() const { return bytes_; }
  std::uint64_t dropped() const { return dropped_; }

 private:
  struct Slot {
    std::uint64_t seq = 0;
    bool live = false;
    Message message;
  };
  void drop(Slot& slot);
  void trim_front();

  std::size_t max_bytes_, max_messages_;
  // Oldest first, in increasing seq; dropped slots stay (emptied) until the front reaches them
  // or there are too many.
  std::deque<Slot> slots_;
  std::unordered_map<std::string, std::uint64_t> keyed_;  // key -> seq of its queued message
  std::uint64_t next_seq_ = 0;
  std::size_t live_ = 0, bytes_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace uav::viewer
