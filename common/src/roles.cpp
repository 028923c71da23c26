#include "uav/roles.hpp"

#include <algorithm>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>

namespace uav::roles {
namespace {

std::vector<Role>& store() {
  static std::vector<Role> roles;
  return roles;
}

}  // namespace

table::TopicRow ack_row(std::string_view ack_topic, std::string_view meaning) {
  return {ack_topic, table::kAckType, "handshake", "handshake", "record_handshake", false, meaning};
}

void add(Role role) {
  std::set<std::string_view> taken = {"run", "vehicle", "wind", "world", "services", "vehicles"};
  for (const Role& r : store()) {
    if (r.name == role.name) throw std::logic_error("role " + std::string(role.name) + " twice");
    for (const Section& s : r.sections) taken.insert(s.name);
  }
  for (const Section& s : role.sections) {
    if (!taken.insert(s.name).second) {
      throw std::logic_error("role " + std::string(role.name) + ": section " + std::string(s.name) +
                             " is taken");
    }
  }
  if (role.executables.empty()) {
    throw std::logic_error("role " + std::string(role.name) + " has no executable");
  }
  store().push_back(std::move(role));
}

const std::vector<Role>& all() {
  static std::once_flag once;
  std::call_once(once, [] {
    register_all();
    std::stable_sort(store().begin(), store().end(),
                     [](const Role& a, const Role& b) { return a.start_order < b.start_order; });
  });
  return store();
}

const Role* find(std::string_view name) {
  for (const Role& r : all()) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

const Section* section(std::string_view name) {
  for (const Role& r : all()) {
    for (const Section& s : r.sections) {
      if (s.name == name) return &s;
    }
  }
  return nullptr;
}

}  // namespace uav::roles
