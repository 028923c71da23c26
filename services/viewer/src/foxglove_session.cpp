#include "foxglove_session.hpp"

#include <nlohmann/json.hpp>

namespace uav::viewer::foxglove {

using nlohmann::json;

namespace {

std::string dump(const json& j) { return j.dump(-1, ' ', false, json::error_handler_t::replace); }

// What the client sent, quoted in a status: at most 80 characters of it.
std::string quote(const json& j) {
  std::string s = dump(j);
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  return s;
}

// The statuses of one message, counted past the first kMaxStatusesPerMessage.
struct Statuses {
  std::vector<std::string>& out;
  std::size_t more = 0;
  void add(Level level, const std::string& message) {
    if (out.size() < kMaxStatusesPerMessage) {
      out.push_back(status_json(level, message));
    } else {
      ++more;
    }
  }
  void finish() {
    if (more > 0) {
      out.push_back(status_json(
          Level::kError, "and " + std::to_string(more) + " more error(s) in the same message"));
    }
  }
};

}  // namespace

std::string status_json(Level level, const std::string& message) {
  return dump({{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}});
}

Session::Outcome Session::handle(std::string_view payload, bool binary) {
  Outcome o;
  Statuses st{o.statuses};
  [&] {
    if (binary) {
      st.add(Level::kError,
             "binary client messages are not supported: this server takes no client publishing "
             "nor service calls");
      return;
    }
    if (payload.size() > limits_.max_message_bytes) {
      st.add(Level::kError, "a message of " + std::to_string(payload.size()) +
                                " bytes: this server takes at most " +
                                std::to_string(limits_.max_message_bytes));
      return;
    }
    if (!json_depth_within(payload, limits_.max_json_depth)) {
      st.add(Level::kError, "JSON nested deeper than " + std::to_string(limits_.max_json_depth) +
                                " levels: refused unread");
      return;
    }
    const json j = json::parse(payload.begin(), payload.end(), nullptr, false);
    if (j.is_discarded() || !j.is_object() || !j.contains("op") || !j["op"].is_string()) {
      st.add(Level::kError, "not a JSON object with a string 'op'");
      return;
    }
    const std::string& op = j["op"].get_ref<const std::string&>();
    if (op == "subscribe") {
      const auto it = j.find("subscriptions");
      if (it == j.end() || !it->is_array()) {
        st.add(Level::kError, "subscribe: 'subscriptions' must be a list of {id, channelId}");
        return;
      }
      std::size_t refused = 0;
      for (const json& s : *it) {
        const auto id = s.is_object() ? s.find("id") : s.end();
        const auto ch = s.is_object() ? s.find("channelId") : s.end();
        if (!s.is_object() || id == s.end() || ch == s.end() || !id->is_number_unsigned() ||
            !ch->is_number_unsigned() || id->get<std::uint64_t>() > UINT32_MAX) {
          st.add(Level::kError,
                 "subscribe: each subscription needs an unsigned 32-bit id and a channelId: " +
                     quote(s));
          continue;
        }
        const auto sub = static_cast<std::uint32_t>(id->get<std::uint64_t>());
        const std::uint64_t channel = ch->get<std::uint64_t>();
        if (channel == 0 || channel > n_channels_) {
          st.add(Level::kError, "subscribe: no channel " + std::to_string(channel));
          continue;
        }
        if (subscriptions_.count(sub) != 0) {
          st.add(Level::kError,
                 "subscribe: subscription id " + std::to_string(sub) + " is already in use");
          continue;
        }
        if (subscriptions_.size() >= limits_.max_subscriptions) {
          ++refused;
          continue;
        }
        subscriptions_.emplace(sub, static_cast<std::uint32_t>(channel));
        o.subscribed.emplace_back(sub, static_cast<std::uint32_t>(channel));
      }
      if (refused > 0) {
        st.add(Level::kError, "subscribe: at most " + std::to_string(limits_.max_subscriptions) +
                                  " subscriptions per connection: " + std::to_string(refused) +
                                  " refused");
      }
    } else if (op == "unsubscribe") {
      const auto it = j.find("subscriptionIds");
      if (it == j.end() || !it->is_array()) {
        st.add(Level::kError, "unsubscribe: 'subscriptionIds' must be a list of ids");
        return;
      }
      for (const json& id : *it) {
        const auto found =
            id.is_number_unsigned() && id.get<std::uint64_t>() <= UINT32_MAX
                ? subscriptions_.find(static_cast<std::uint32_t>(id.get<std::uint64_t>()))
                : subscriptions_.end();
        if (found == subscriptions_.end()) {
          st.add(Level::kWarning, "unsubscribe: no subscription " + quote(id));
          continue;
        }
        o.unsubscribed.push_back(found->second);
        subscriptions_.erase(found);
      }
    } else {
      st.add(Level::kError, "operation '" + (op.size() <= 64 ? op : op.substr(0, 61) + "...") +
                                "' is not supported: this server has the capability 'time' "
                                "only (subscribe and unsubscribe)");
    }
  }();
  st.finish();
  return o;
}

}  // namespace uav::viewer::foxglove
