// The detector role's tick (uav_detector): from the vehicle and the person of the tick to the
// frame it writes. The DDS node, the composed process and uav_floor all call this, so the three
// cannot drift.
//
// Reads (lockstep): vehicle/state, target/state and world/walkers of tick k (the truth: a camera
// on the vehicle sees the world; the map, the world's world/octomap, before the first tick). Steps
// at detector.rate_hz; every step is a frame (a frame may see nothing), written on
// sensors/detections tagged with the state's tick, at most kMaxDetections detections.
#pragma once

#include <octomap/OcTree.h>

#include <cstddef>
#include <vector>

#include "detector/camera.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::detector {

constexpr std::size_t kMaxDetections = 16;  // the IDL bound of TargetDetections

struct StepInputs {
  VehicleSample vehicle;              // tick k, the truth
  TargetSample target;                // tick k, the truth
  std::vector<WalkerSample> walkers;  // tick k, the world's walkers (world/walkers)
};

using StepOutputs = DetectionsSample;

// One vehicle's camera (vehicle i of the run, with its own draws: Scenario::detector_of), seeing
// through `map` (nullptr: an empty world), which must outlive it.
class Step {
 public:
  Step(const Scenario& s, const octomap::OcTree* map, std::size_t vehicle);
  StepOutputs step(const StepInputs& in, const TickInfo& t);

 private:
  Camera camera_;
};

}  // namespace uav::detector
