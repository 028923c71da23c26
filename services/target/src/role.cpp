// The target role, declared once (uav/roles.hpp): what the registry, the topic table, the
// scenario and the tools know of it.
#include "uav/roles.hpp"
#include "uav/scenario.hpp"

namespace uav::target {
roles::Role role() {
  roles::Role r;
  r.name = "target";
  r.executables = {"uav_target_scripted", "uav_target_planner"};
  r.answers_ticks = true;
  r.start_order = 30;
  r.meaning =
      "the walking person: scripted line or sine, or OMPL's RRT-Connect (uav_target_planner)";
  r.topics = {
      roles::ack_row("sim/ack/target", "the target's lockstep answers"),
      {"target/path", "uav::msg::TargetPath", "latched", "latched", "record_latched", true,
       "the path the person walks"},
      {"target/state", "uav::msg::TargetState", "control", "watched", "record", false,
       "the person at the tick"},
  };
  // A person's keys: the target section's, and a vehicle's own target: (scenario.cpp).
  r.sections = {{"target", [](Scenario& s) { return person_schema(s.target, "target"); },
                 [](const Scenario& s) { return s.target.rate_hz; }, nullptr}};
  return r;
}

}  // namespace uav::target
