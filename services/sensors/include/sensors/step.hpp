// The sensors role's tick (uav_sensors): from the vehicle states of the tick to the beams and,
// with the navigation sensors on, the IMU, the position fix and the altimeter it writes. The DDS
// node, the composed process and uav_floor all call this, so the three cannot drift.
//
// Reads (lockstep): vehicle/state of tick k, this vehicle's and the others' (spheres of
// vehicle.radius_m the beams meet), and world/walkers of tick k (the world role's; the map, its
// world/octomap, before the first tick). Writes sensors/imu (each step with sensors.imu),
// sensors/position and sensors/altimeter (on the ticks of their rates) and, last,
// sensors/proximity tagged with the state's tick.
#pragma once

#include <octomap/OcTree.h>

#include <cstddef>
#include <optional>
#include <vector>

#include "sensors/navigation.hpp"
#include "sensors/proximity.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::sensors {

struct StepInputs {
  VehicleSample vehicle;              // tick k, the truth
  std::vector<VehicleSample> others;  // tick k, every other vehicle of the run, in the run's order
  std::vector<WalkerSample> walkers;  // tick k, the world's walkers (world/walkers)
};

struct StepOutputs {
  std::optional<ImuSample> imu;
  std::optional<PositionFixSample> fix;
  std::optional<AltimeterSample> altimeter;
  ProximitySample proximity;
};

// One vehicle's sensors (vehicle i of the run, with its own noise: Scenario::sensors_of), casting
// over `map`, which must outlive it.
class Step {
 public:
  Step(const Scenario& s, const octomap::OcTree& map, std::size_t vehicle);
  StepOutputs step(const StepInputs& in, const TickInfo& t);

 private:
  ProximitySensors beams_;
  std::optional<NavigationSensors> navigation_;  // none without navigation sensors
  double range_m_;
  double vehicle_radius_m_;
};

}  // namespace uav::sensors
