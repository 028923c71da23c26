// The target role's tick (uav_target_scripted, uav_target_planner): from the tick to the person's
// state it writes. The DDS node (either executable), the composed process and uav_floor all call
// this, so the three cannot drift. (The other people, the walkers, are the world role's.)
//
// Reads (lockstep): sim/clock of tick k only: the target is a function of simulation time. Writes
// target/state of the vehicle's person at the tick's time.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <vector>

#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::target {

// Person p of the run (Scenario::person) at simulation time t [s]: the scripted walk or the
// planned path, as the executable playing the role walks it (tick and time_s are the step's).
using PersonAt = std::function<TargetSample(std::size_t person, double time_s)>;

struct StepInputs {};  // the tick alone

struct StepOutputs {
  TargetSample state;
};

// Vehicle i's person.
class Step {
 public:
  Step(const Scenario& s, std::size_t vehicle, PersonAt at);
  StepOutputs step(const StepInputs& in, const TickInfo& t);

 private:
  PersonAt at_;
  std::size_t person_;
};

}  // namespace uav::target
