#include "detector/step.hpp"

#include <optional>

namespace uav::detector {

Step::Step(const Scenario& s, const octomap::OcTree* map, std::size_t vehicle)
    : camera_(s.detector_of(vehicle), map, s.run.rate_hz, s.run.dt() * s.period_ticks("detector")) {
}

StepOutputs Step::step(const StepInputs& in, const TickInfo&) {
  const std::optional<Frame> f = camera_.step(in.vehicle, in.target, in.walkers);
  DetectionsSample out;
  out.tick = in.vehicle.tick;
  out.time_s = in.vehicle.time_s;
  out.measurement_time_s = f ? f->measurement_time_s : in.vehicle.time_s;
  if (f) {
    for (const Detection& d : f->detections) {
      if (out.detections.size() >= kMaxDetections) break;
      DetectionSample x;
      x.azimuth_rad = d.azimuth_rad;
      x.elevation_rad = d.elevation_rad;
      x.range_m = d.range_m;
      x.sigma_bearing_rad = d.sigma_bearing_rad;
      x.sigma_range_m = d.sigma_range_m;
      out.detections.push_back(x);
    }
  }
  return out;
}

}  // namespace uav::detector
