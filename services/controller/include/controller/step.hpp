// The controller role's tick (uav_controller): from the inputs its ports give a tick to the
// rotor thrusts, the debug record and the failsafe status it writes. The DDS node, the composed
// process and uav_floor all call this, so the three cannot drift.
//
// Reads (lockstep): the vehicle of tick k (the estimate in a run with an estimator, else the
// truth); of tick k-1 the tracker's person (a run with a tracker) or the person itself (one
// without), and the avoidance command; absent at tick 0 or without their writer. Writes, tagged
// with the vehicle's tick, control/debug, control/status and, last, control/motors.
//
// With a tracker the person is followed once the track is initialised at all, and the failsafe
// acts on the track's age (the time since its newest detection). No avoidance in the run: the
// avoidance term is zero; one in the run but silent: blind.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "controller/follow_controller.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::controller {

struct StepInputs {
  VehicleSample vehicle;                     // tick k: the estimate's pose, or the truth
  std::optional<TrackSample> track;          // tick k-1, a run with a tracker
  std::optional<TargetSample> target;        // tick k-1, a run without one
  std::optional<AvoidanceSample> avoidance;  // tick k-1
};

struct StepOutputs {
  std::int64_t tick = 0;  // the vehicle's: of every output
  double time_s = 0.0;
  Output control;             // the thrusts, the debug record, the stage and why
  double max_tilt_rad = 0.0;  // [rad] the roll and pitch limit, for the debug record
};

// One vehicle's controller (vehicle i of the run).
class Step {
 public:
  Step(const Scenario& s, std::size_t vehicle);
  StepOutputs step(const StepInputs& in, const TickInfo& t);

 private:
  FollowController controller_;
  bool tracked_;        // the run has a tracker: follow its track
  bool has_avoidance_;  // the run has an avoidance role
  double max_tilt_rad_;
};

}  // namespace uav::controller
