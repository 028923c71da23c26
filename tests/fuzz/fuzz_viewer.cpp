// Fuzz target: the viewer's handling of what a Foxglove client sends (foxglove::Session, as the
// server runs it on every message of a connection), with the limits of client_limits.hpp. The
// input is a conversation: messages separated by 0xff bytes (never in UTF-8 text), each a text
// message unless it starts with 0x00 (then binary). Checked after every message: nothing
// crashes or throws, every answer is a status message of bounded size and count, the
// subscriptions stay within their cap and agree with what was reported added and removed.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <string_view>

#include "client_limits.hpp"
#include "foxglove_session.hpp"

namespace {

constexpr std::size_t kChannels = 5;

void check(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using uav::viewer::foxglove::Session;
  uav::viewer::Limits limits;
  limits.max_subscriptions = 16;  // small, so that inputs reach the cap
  Session session(kChannels, limits);
  std::map<std::uint32_t, int> per_channel;  // from what handle() reported
  const std::string_view all(reinterpret_cast<const char*>(data), size);
  std::size_t at = 0;
  while (at <= all.size()) {
    const std::size_t end = std::min(all.find('\xff', at), all.size());
    std::string_view message = all.substr(at, end - at);
    at = end + 1;
    const bool binary = !message.empty() && message.front() == '\0';
    if (binary) message.remove_prefix(1);
    const Session::Outcome o = session.handle(message, binary);
    check(o.statuses.size() <= uav::viewer::foxglove::kMaxStatusesPerMessage + 1);
    for (const std::string& s : o.statuses) {
      check(s.size() < 1024);
      const nlohmann::json j = nlohmann::json::parse(s, nullptr, false);
      check(j.is_object() && j.value("op", "") == "status" && j.contains("message"));
    }
    for (const auto& [sub, channel] : o.subscribed) {
      check(channel >= 1 && channel <= kChannels);
      check(session.subscriptions().count(sub) == 1);
      ++per_channel[channel];
    }
    for (const std::uint32_t channel : o.unsubscribed) --per_channel[channel];
    check(session.subscriptions().size() <= limits.max_subscriptions);
    std::map<std::uint32_t, int> held;
    for (const auto& [sub, channel] : session.subscriptions()) ++held[channel];
    for (const auto& [channel, n] : per_channel) {
      check(n >= 0);
      check(n == (held.count(channel) ? held[channel] : 0));
    }
    (void)uav::viewer::json_depth_within(message, limits.max_json_depth);
  }
  return 0;
}
