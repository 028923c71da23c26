// The avoidance role's tick (uav_avoidance): from the inputs its ports give a tick to the command
// it writes. The DDS node, the composed process and uav_floor all call this, so the three cannot
// drift.
//
// Reads (lockstep): the vehicle of tick k (the estimate in a run with an estimator, else the
// truth), the person and the beams of tick k-1 (either absent at tick 0 or in a run without its
// writer). Writes avoidance/command tagged with the vehicle's tick.
//
// Flying on an estimate, the beams' ranges become points again with the estimated pose of the
// beams' own tick (kept over the last few steps), along each beam's body direction, as a real
// vehicle knows its sensors; on the truth, the sensors' hit points are used as they are. Beams
// older than controller.sensing_timeout_s (or none, in a run with sensors) make the command blind
// (sensing_ok false): the controller then holds position.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>

#include "avoidance/vortex_field.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::avoidance {

struct StepInputs {
  VehicleSample vehicle;                 // tick k: the estimate's pose, or the truth
  std::optional<TargetSample> target;    // tick k-1
  std::optional<ProximitySample> beams;  // tick k-1
};

using StepOutputs = AvoidanceSample;

// One vehicle's avoidance (vehicle i of the run).
class Step {
 public:
  Step(const Scenario& s, std::size_t vehicle);
  StepOutputs step(const StepInputs& in, const TickInfo& t);

 private:
  static constexpr std::size_t kPosesKept = 8;
  VortexField field_;
  bool estimated_;    // the run has an estimator: the vehicle is an estimate
  bool has_sensors_;  // the run has sensors: no beams is blind
  double sensing_timeout_s_;
  std::deque<VehicleSample> poses_;  // the estimates of the last steps, the newest last
};

}  // namespace uav::avoidance
