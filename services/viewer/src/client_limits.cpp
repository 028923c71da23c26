#include "client_limits.hpp"

#include <algorithm>
#include <cctype>
#include <utility>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace uav::viewer {

bool json_depth_within(std::string_view text, std::size_t max_depth) {
  std::size_t depth = 0;
  bool in_string = false, escaped = false;
  for (const char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
      continue;
    }
    switch (c) {
      case '"':
        in_string = true;
        break;
      case '[':
      case '{':
        if (++depth > max_depth) return false;
        break;
      case ']':
      case '}':
        if (depth > 0) --depth;
        break;
      default:
        break;
    }
  }
  return true;
}

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

bool digits(std::string_view s) {
  return !s.empty() && s.size() <= 5 &&
         std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c) != 0; });
}

}  // namespace

bool loopback_origin(std::string_view origin) {
  const std::string o = lower(origin);
  std::string_view rest(o);
  if (rest.substr(0, 7) == "http://") {
    rest.remove_prefix(7);
  } else if (rest.substr(0, 8) == "https://") {
    rest.remove_prefix(8);
  } else {
    return false;
  }
  std::string_view host = rest, port;
  if (!rest.empty() && rest.front() == '[') {
    const std::size_t close = rest.find(']');
    if (close == std::string_view::npos) return false;
    host = rest.substr(0, close + 1);
    port = rest.substr(close + 1);
  } else if (const std::size_t colon = rest.find(':'); colon != std::string_view::npos) {
    host = rest.substr(0, colon);
    port = rest.substr(colon);
  }
  if (!port.empty() && !(port.front() == ':' && digits(port.substr(1)))) return false;
  return host == "127.0.0.1" || host == "localhost" || host == "[::1]";
}

bool origin_allowed(std::string_view origin, const std::vector<std::string>& allowed) {
  if (origin.empty() || loopback_origin(origin)) return true;
  const std::string o = lower(origin);
  return std::any_of(allowed.begin(), allowed.end(), [&](const std::string& a) {
    std::string want = lower(a);
    while (!want.empty() && want.back() == '/') want.pop_back();
    return !want.empty() && want == o;
  });
}

void release_memory() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

void SendQueue::drop(Slot& slot) {
  bytes_ -= slot.message.bytes();
  --live_;
  ++dropped_;
  slot.live = false;
  if (!slot.message.key.empty()) {
    const auto k = keyed_.find(slot.message.key);
    if (k != keyed_.end() && k->second == slot.seq) keyed_.erase(k);
  }
  slot.message = Message{};
}

void SendQueue::trim_front() {
  while (!slots_.empty() && !slots_.front().live) slots_.pop_front();
}

std::size_t SendQueue::push(Message m) {
  const std::uint64_t before = dropped_;
  const std::uint64_t seq = next_seq_++;
  if (!m.key.empty()) {
    const auto k = keyed_.find(m.key);
    if (k != keyed_.end()) {
      const auto it = std::lower_bound(slots_.begin(), slots_.end(), k->second,
                                       [](const Slot& s, std::uint64_t v) { return s.seq < v; });
      if (it != slots_.end() && it->seq == k->second && it->live) drop(*it);
    }
    keyed_[m.key] = seq;
  }
  bytes_ += m.bytes();
  ++live_;
  slots_.push_back(Slot{seq, true, std::move(m)});
  // The oldest go first; the newest (the back) stays whatever its size.
  while (live_ > 1 && (bytes_ > max_bytes_ || live_ > max_messages_)) {
    trim_front();
    drop(slots_.front());
  }
  trim_front();
  // Replaced messages leave empty slots behind: never more than as many as the live ones.
  if (slots_.size() > 2 * live_ + 16) {
    slots_.erase(
        std::remove_if(slots_.begin(), slots_.end(), [](const Slot& s) { return !s.live; }),
        slots_.end());
  }
  return static_cast<std::size_t>(dropped_ - before);
}

std::optional<SendQueue::Message> SendQueue::pop() {
  trim_front();
  if (slots_.empty()) return std::nullopt;
  Slot& s = slots_.front();
  if (!s.message.key.empty()) {
    const auto k = keyed_.find(s.message.key);
    if (k != keyed_.end() && k->second == s.seq) keyed_.erase(k);
  }
  Message m = std::move(s.message);
  bytes_ -= m.bytes();
  --live_;
  slots_.pop_front();
  trim_front();
  return m;
}

}  // namespace uav::viewer
