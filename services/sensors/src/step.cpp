#include "sensors/step.hpp"

namespace uav::sensors {

Step::Step(const Scenario& s, const octomap::OcTree& map, std::size_t vehicle)
    : beams_(map, s.sensors_of(vehicle)),
      range_m_(s.sensors.range_m),
      vehicle_radius_m_(s.vehicle.radius_m) {
  if (s.sensors.navigation()) {
    navigation_.emplace(s.sensors_of(vehicle), s.run.rate_hz,
                        s.run.dt() * s.period_ticks("sensors"));
  }
}

StepOutputs Step::step(const StepInputs& in, const TickInfo&) {
  StepOutputs out;
  if (navigation_) {
    NavigationReadings r = navigation_->step(in.vehicle);
    out.imu = r.imu;
    out.fix = r.fix;
    out.altimeter = r.altimeter;
  }
  // The other vehicles of the tick: obstacles the beams meet.
  std::vector<MovingSphere> others;
  others.reserve(in.others.size());
  for (const VehicleSample& o : in.others) others.push_back(sphere_of(o, vehicle_radius_m_));
  out.proximity.tick = in.vehicle.tick;
  out.proximity.time_s = in.vehicle.time_s;
  out.proximity.range_max_m = range_m_;
  out.proximity.beams = beams_.cast(in.vehicle, others, in.walkers);
  return out;
}

}  // namespace uav::sensors
