// The estimator role's tick (uav_estimator, uav_estimator_truth): from the inputs its ports give a
// tick to vehicle/estimate. The DDS node, the composed process and uav_floor all call this, so the
// three cannot drift.
//
// Step (uav_estimator) reads (lockstep): sensors/imu of tick k, which it predicts on; the newest
// position fix and altimeter sample at or before k (their writer's rate: a sample is fused once,
// on the first tick that sees it, at its measurement time). The filter starts on the first IMU
// sample, from the declared start pose plus estimator.initial_position_error_m. Writes
// vehicle/estimate tagged with the IMU sample's tick.
//
// TruthStep (uav_estimator_truth) passes vehicle/state of tick k through, covariance zero.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "estimator/ekf.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::estimator {

struct StepInputs {
  ImuSample imu;                             // tick k
  std::optional<PositionFixSample> fix;      // the newest at or before k
  std::optional<AltimeterSample> altimeter;  // the newest at or before k (a run with one)
};

using StepOutputs = EstimateSample;

// One vehicle's filter (vehicle i of the run).
class Step {
 public:
  Step(const Scenario& s, std::size_t vehicle);
  StepOutputs step(const StepInputs& in, const TickInfo& t);

 private:
  EkfConfig config_;
  InitialState initial_;
  std::optional<Ekf> ekf_;  // from the first IMU sample
  std::int64_t last_fix_tick_ = -1, last_altimeter_tick_ = -1;
};

// The role played by the truth: vehicle/state of tick k as the estimate.
class TruthStep {
 public:
  StepOutputs step(const VehicleSample& truth, const TickInfo& t);
};

}  // namespace uav::estimator
