// The dynamics role, declared once (uav/roles.hpp): what the registry, the topic table, the
// scenario and the tools know of it. The lockstep master: it publishes the ticks and reads every
// answer, so it has no ack topic; its settings are the sections of no role (vehicle, wind).
#include "uav/roles.hpp"
#include "uav/scenario.hpp"

namespace uav::dynamics {

roles::Role role() {
  roles::Role r;
  r.name = "dynamics";
  r.executables = {"uav_dynamics"};
  r.required = true;
  r.control_path = true;
  r.start_order = 90;
  r.meaning = "Simbody rigid body; the lockstep master";
  r.topics = {
      {"sim/clock", "uav::msg::SimClock", "control", "control", "record", false,
       "the tick: index, simulation time, mode; end_of_run closes the run"},
      {"sim/end", "uav::msg::SimEnd", "latched", "latched", "record_latched", true,
       "the end of the run, once (the services that need no per-tick clock read this)"},
      {"vehicle/state", "uav::msg::VehicleState", "control", "control", "record", false,
       "ground truth 12-state of the rigid body at the tick"},
      {"sim/events", "uav::msg::SimEvent", "control", "control", "record", false,
       "start, end, motors cut, faults; contacts (crash, touchdown) with what was hit, which, "
       "speed, "
       "clearance and position as fields"},
      {"world/wind", "uav::msg::WindState", "control", "control", "record", false,
       "the wind the dynamics applies: mean plus Dryden gusts, world frame"},
  };
  return r;
}

}  // namespace uav::dynamics
