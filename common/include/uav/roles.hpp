// The registry of roles. Each role is declared once, in its own folder (services/ROLE/src/role.cpp,
// registered there with uav_add_role in its CMakeLists.txt): its name, executables, whether a run
// needs it and whether it answers ticks, its meaning, its settings section (the Schema: keys,
// defaults, ranges, units, meanings; and its rate key) and the topic-table rows of the topics it
// writes, its ack topic's included. Every list that names roles is derived from this one: the
// topic table (uav/topic_table.hpp), the scenario's sections and their checks, the composed
// process, the DDS Security permissions (deploy/security/make-keys.sh reads `uav_scenario
// roles`), deploy/run.sh's role lists and the docs' tables (tools/topic-table).
//
// The build collects the roles (cmake: uav_add_role) into one generated source that registers
// them explicitly, in a library uav_core links: no static initialiser the linker could drop.
// DDS-free, like the rest of uav_core.
#pragma once

#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "uav/params.hpp"
#include "uav/topic_table.hpp"

namespace uav {
struct Scenario;
}

namespace uav::roles {

// A role's settings section: the scenario's top-level key, its Schema bound to where the
// scenario keeps the section's values (a typed member, or Scenario::config<T>(name) for a role
// uav_core does not know), and its tick rate.
struct Section {
  std::string_view name;                    // the YAML section, e.g. "sensors"
  std::function<Schema(Scenario&)> schema;  // the section's declaration, bound to `s`'s values
  // The section's rate_hz key [Hz] (0: run.rate_hz); empty: the role ticks at run.rate_hz.
  std::function<double(const Scenario&)> rate_hz;
  // Checks across the section's keys (and the rest of the scenario) beyond each key's range;
  // throws ParamError naming the file, the keys and the values. Empty: none.
  std::function<void(const Scenario&)> check;
};

// The section `name` of a built-in role, kept in the typed member `member` of Scenario and
// declared by `schema`; its rate key is the config's rate_hz.
template <typename Config, typename Member>
Section typed_section(std::string_view name, Member member, Schema (*schema)(Config&),
                      std::function<void(const Scenario&)> check = nullptr) {
  return {name, [member, schema](Scenario& s) { return schema(s.*member); },
          [member](const Scenario& s) { return (s.*member).rate_hz; }, std::move(check)};
}

struct Role {
  std::string_view name;                      // the key under `services:`, e.g. "sensors"
  std::vector<std::string_view> executables;  // this project's executables for it; first: default
  bool required = false;                      // every run names it
  bool answers_ticks = false;  // answers every lockstep tick (by an output, or on its ack topic)
  // Realtime runs put it under SCHED_FIFO where allowed (deploy/run.sh): dynamics and the
  // control path.
  bool control_path = false;
  // Lower starts first (deploy/run.sh, uav_composed, `uav_scenario services`); the lockstep
  // master, dynamics, last: the others must be listening.
  int start_order = 50;
  std::string_view meaning;
  // The topics it writes, its ack topic sim/ack/ROLE included (table::ack_row). Rows of text
  // with static storage (string literals).
  std::vector<table::TopicRow> topics;
  std::vector<Section> sections;  // its settings sections (most roles: one, named as the role)
};

// The ack topic row of `role`: sim/ack/ROLE, LockstepAck, handshake, with `meaning`.
table::TopicRow ack_row(std::string_view ack_topic, std::string_view meaning);

// Every role, in start order.
const std::vector<Role>& all();
// The role named `name`, or nullptr.
const Role* find(std::string_view name);
// The settings section named `name` of any role, or nullptr.
const Section* section(std::string_view name);

// Called once by all(), from the source the build generates (cmake/roles.cmake): add() for each
// role uav_add_role declared.
void register_all();
// Adds a role; throws std::logic_error when its name, a section or a topic is taken.
void add(Role role);

}  // namespace uav::roles
