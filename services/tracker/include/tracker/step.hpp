// The tracker role's tick (uav_tracker): from the vehicle and the detector's newest frame to the
// person's track it writes. The DDS node, the composed process and uav_floor all call this, so
// the three cannot drift.
//
// Reads (lockstep): the vehicle of tick k (the estimate in a run with an estimator, else the
// truth), kept as the poses the frames are placed with; the detector's newest frame at or before
// k (its rate: a frame is taken once, on the first tick that sees it). Writes target/estimate,
// predicted to the vehicle's time and tagged with the tick; its yaw is the heading of the walk,
// held while the person (nearly) stands.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "tracker/tracker.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::tracker {

struct StepInputs {
  VehicleSample vehicle;                   // tick k: the estimate's pose, or the truth
  std::optional<DetectionsSample> frames;  // the newest at or before k
};

using StepOutputs = TrackSample;

// The track of vehicle i's person.
class Step {
 public:
  Step(const Scenario& s, std::size_t vehicle);
  StepOutputs step(const StepInputs& in, const TickInfo& t);

 private:
  static constexpr double kMovingSpeed_mps = 0.2;  // slower: the heading is held
  Tracker tracker_;
  std::int64_t last_frame_ = -1;
  double yaw_rad_;
};

}  // namespace uav::tracker
