#include "avoidance/step.hpp"

#include "uav/beams.hpp"
#include "uav/math.hpp"

namespace uav::avoidance {

Step::Step(const Scenario& s, std::size_t vehicle)
    : field_(s.avoidance, follow_offset(s.controller_of(vehicle)),
             s.controller.avoidance_accel_gain),
      estimated_(s.services.has("estimator")),
      has_sensors_(s.services.has("sensors")),
      sensing_timeout_s_(s.controller.sensing_timeout_s) {}

StepOutputs Step::step(const StepInputs& inputs, const TickInfo& t) {
  Input in;
  in.vehicle = inputs.vehicle;
  in.has_target = inputs.target.has_value();
  if (in.has_target) in.target = *inputs.target;
  if (estimated_) {
    poses_.push_back(in.vehicle);
    if (poses_.size() > kPosesKept) poses_.pop_front();
  }
  const std::optional<ProximitySample>& beams = inputs.beams;
  if (beams && estimated_) {
    // Flying on an estimate: each range from the estimated pose along the beam's body
    // direction (the beams start at the centre), as a real vehicle knows its sensors. The pose
    // is the estimate of the beams' own tick when this role stepped on it, else the newest.
    const VehicleSample* pose = &poses_.back();
    for (const VehicleSample& p : poses_) {
      if (p.tick == beams->tick) pose = &p;
    }
    const math::Mat3 r = math::rotation_from_euler(pose->euler_rad);
    for (std::size_t i = 0; i < kBeamCount; ++i) {
      const BeamSample& b = beams->beams[i];
      if (!b.hit) continue;
      // The sensors' own expression: with the truth for an estimate, the same points bit for bit.
      const math::Vec3 dir = (r * beam_direction_body(i)).normalized();
      const math::Vec3 p = pose->position_m + b.range_m * dir;
      in.hits_m.emplace_back(p.x(), p.y());
      in.hit_velocities_mps.push_back(b.hit_velocity_mps);
    }
  } else if (beams) {
    for (const BeamSample& b : beams->beams) {
      if (!b.hit) continue;
      in.hits_m.emplace_back(b.hit_point_m.x(), b.hit_point_m.y());
      in.hit_velocities_mps.push_back(b.hit_velocity_mps);
    }
  }
  AvoidanceSample out = field_.step(in, t.dt_s);
  out.tick = in.vehicle.tick;
  out.time_s = in.vehicle.time_s;
  // Beams older than the sensing timeout (sensors dead or hung) make the command blind: the
  // controller then holds position instead of flying on into what it cannot see.
  out.sensing_ok =
      !has_sensors_ || (beams && in.vehicle.time_s - beams->time_s <= sensing_timeout_s_);
  return out;
}

}  // namespace uav::avoidance
