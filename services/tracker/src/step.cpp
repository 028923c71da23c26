#include "tracker/step.hpp"

#include <cmath>
#include <vector>

namespace uav::tracker {

Step::Step(const Scenario& s, std::size_t vehicle)
    : tracker_(s.tracker), yaw_rad_(s.target_of(vehicle).heading_rad) {}

StepOutputs Step::step(const StepInputs& in, const TickInfo& t) {
  const VehicleSample& v = in.vehicle;
  tracker_.add_pose(v);
  if (in.frames && in.frames->tick != last_frame_) {
    last_frame_ = in.frames->tick;
    std::vector<DetectionIn> detections;
    for (const DetectionSample& d : in.frames->detections) {
      DetectionIn x;
      x.azimuth_rad = d.azimuth_rad;
      x.elevation_rad = d.elevation_rad;
      x.range_m = d.range_m;
      x.sigma_bearing_rad = d.sigma_bearing_rad;
      x.sigma_range_m = d.sigma_range_m;
      detections.push_back(x);
    }
    tracker_.update(in.frames->measurement_time_s, detections);
  }
  const Track k = tracker_.estimate(v.time_s);
  // The heading of the walk, held while the person (nearly) stands.
  if (k.velocity_mps.norm() > kMovingSpeed_mps) {
    yaw_rad_ = std::atan2(k.velocity_mps.y(), k.velocity_mps.x());
  }
  TrackSample out;
  out.tick = t.tick;
  out.time_s = v.time_s;
  out.initialised = k.initialised;
  out.lost = k.lost;
  out.last_detection_s = k.last_detection_s;
  out.position_m = math::Vec3(k.position_m.x(), k.position_m.y(), 0.0);
  out.velocity_mps = math::Vec3(k.velocity_mps.x(), k.velocity_mps.y(), 0.0);
  out.yaw_rad = yaw_rad_;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) out.covariance[4 * i + j] = k.covariance(i, j);
  }
  out.accepted = static_cast<std::uint32_t>(k.accepted);
  out.rejected = static_cast<std::uint32_t>(k.rejected);
  return out;
}

}  // namespace uav::tracker
