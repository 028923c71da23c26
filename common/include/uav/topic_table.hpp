// The one table of the system's topics and roles, derived from the registry of roles
// (uav/roles.hpp: each role declares its topics' rows in its own folder); docs/ARCHITECTURE.md is
// generated from it and from the services' port declarations. DDS-free: the scenario loader, the
// tools and the docs read it too.
//  - A topic: its name, IDL type, the QoS profile (deploy/qos/profiles.xml) its writers and
//    readers use in each time mode, the recorder's profile, and whether it is latched.
//  - A role: a part of a run a scenario names in `services:`, with its default executable and
//    whether it answers every lockstep tick.
// Who writes and who reads a topic is not in the table: each service declares its ports
// (uav/service.hpp), announces them on sim/hello, and the run's topology follows from those.
#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace uav::table {

struct TopicRow {
  std::string_view name;      // e.g. "vehicle/state"
  std::string_view type;      // IDL type, e.g. "uav::msg::VehicleState"
  std::string_view lockstep;  // QoS profile of writers and readers in lockstep runs
  std::string_view realtime;  // ... in realtime runs
  std::string_view record;    // the recorder's reader profile (nothing lost)
  bool latched;               // transient-local, last sample kept: not part of readiness
  std::string_view meaning;   // one line for the docs
};

struct RoleRow {
  std::string_view name;        // the key under `services:`
  std::string_view executable;  // the default executable (others: roles::find(name))
  bool required;                // every run names it
  bool answers_ticks;           // answers every lockstep tick (by an output, or on its ack topic)
  std::string_view meaning;
};

// Every topic, in the order of the docs: sim/hello, sim/ack/observer, then each role's.
const std::vector<TopicRow>& topics();
// The row of `name`; throws std::out_of_range naming it.
const TopicRow& topic(std::string_view name);
// The type of the lockstep answers (LockstepAck).
inline constexpr std::string_view kAckType = "uav::msg::LockstepAck";
// The topic on which `service` answers ticks: sim/ack/ROLE, one per role, so that the DDS
// Security permissions let each role answer only as itself; every observer ("observer...")
// answers on sim/ack/observer. A reader refuses an ack naming any other service than its
// topic's (uav/validate.hpp).
std::string ack_topic(std::string_view service);
// Every ack topic of the table, in its order.
std::vector<std::string> ack_topics();
// The topics a composed lockstep process delivers in-process (dds::LocalBus): the per-tick data
// (lockstep profiles control and telemetry). Hellos, acks and latched topics stay on DDS.
std::vector<std::string> in_process_topics();
// Whether a topic's samples are per vehicle (each vehicle of a run has its own, keyed by
// vehicle_id: vehicle/state, control/motors, the acks, ...) rather than of the run's world
// (sim/clock, sim/end, sim/hello, world/*: one sample for the run, with the first vehicle's id).
bool per_vehicle(std::string_view topic);
// The profile of `row` in a realtime or lockstep run.
std::string_view profile(const TopicRow& row, bool realtime);
// The profile of a passive viewer's reader: best effort, so it never slows a writer.
std::string_view view_profile(const TopicRow& row);

// Every role, in start order (the master, dynamics, last: the others must be listening).
const std::vector<RoleRow>& roles();
// The row of `name`, or nullptr.
const RoleRow* role(std::string_view name);
// Whether `exe` (a bare name) is one of this project's executables for `role`.
bool is_our_executable(std::string_view role, std::string_view exe);
// The executables of this project for `role`, joined by ", ".
std::string executables_of(std::string_view role);
// Role names joined by ", " (for messages).
std::string role_list();
// An observer is a service outside the roles (e.g. a logger in another DDS vendor) whose name
// starts with "observer"; a run waits for run.observers of them (docs/ARCHITECTURE.md).
bool is_observer(std::string_view service);

}  // namespace uav::table
