// One Foxglove client's side of foxglove.websocket.v1 without its socket: what it subscribed to,
// and what to make of each message it sends (subscribe, unsubscribe; anything else is answered
// with a status error). The server holds one per connection; the fuzz target drives it alone.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "client_limits.hpp"

namespace uav::viewer::foxglove {

enum class Level { kInfo = 0, kWarning = 1, kError = 2 };

// A status message (op "status") as the server sends it.
std::string status_json(Level level, const std::string& message);

// Status messages answering one client message, at most: the rest are counted in a last one.
inline constexpr std::size_t kMaxStatusesPerMessage = 8;

class Session {
 public:
  // Channels are 1..n_channels. Takes the message size, JSON depth and subscription limits.
  Session(std::size_t n_channels, const Limits& limits)
      : n_channels_(n_channels), limits_(limits) {}

  struct Outcome {
    std::vector<std::string> statuses;                                // to send back, in order
    std::vector<std::pair<std::uint32_t, std::uint32_t>> subscribed;  // (subscription, channel)
    std::vector<std::uint32_t> unsubscribed;  // the channel of each subscription removed
  };
  // A message of the client, text or binary. Never throws; at most kMaxStatusesPerMessage + 1
  // statuses, each of bounded length whatever the message.
  Outcome handle(std::string_view payload, bool binary);

  // Subscription id -> channel id.
  const std::map<std::uint32_t, std::uint32_t>& subscriptions() const { return subscriptions_; }

 private:
  std::size_t n_channels_;
  Limits limits_;
  std::map<std::uint32_t, std::uint32_t> subscriptions_;
};

}  // namespace uav::viewer::foxglove
