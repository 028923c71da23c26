// uav_avoidance: the vortex field and its heuristics (report section 4) over the beams' hits.
#include <deque>

#include "avoidance/vortex_field.hpp"
#include "uav/beams.hpp"
#include "uav/convert.hpp"
#include "uav/service.hpp"

namespace uav::avoidance {
namespace {

const char* kAbout =
    "uav_avoidance: repulsive + vortex potential field over the beams' hits, with smoothing,\n"
    "saturation, damping, blending and hysteresis (each switchable in the scenario).\n"
    "Beams older than controller.sensing_timeout make the command blind (sensing_ok false).\n";

class AvoidanceService final : public service::Service {
 public:
  explicit AvoidanceService(const ServiceOptions& o)
      : Service("avoidance", o, service::Kind::kTicking),
        fields_(per_vehicle<VortexField>([this](std::size_t i) {
          return VortexField(scenario().avoidance, scenario().controller_of(i));
        })),
        poses_(vehicle_count()),
        has_sensors_(scenario().services.has("sensors")) {}

 private:
  void step(const service::TickInfo& t) override {
    Input in;
    in.vehicle = vehicle_.sample();
    in.has_target = static_cast<bool>(target_);
    if (in.has_target) in.target = from_msg(*target_);
    std::deque<VehicleSample>& poses = poses_[t.vehicle];
    if (vehicle_.estimated()) {
      poses.push_back(in.vehicle);
      if (poses.size() > kPosesKept) poses.pop_front();
    }
    if (beams_ && vehicle_.estimated()) {
      // Flying on an estimate: each range from the estimated pose along the beam's body
      // direction (the beams start at the centre), as a real vehicle knows its sensors. The pose
      // is the estimate of the beams' own tick when this service stepped on it, else the newest.
      const VehicleSample* pose = &poses.back();
      for (const VehicleSample& p : poses) {
        if (p.tick == beams_->tick()) pose = &p;
      }
      const math::Mat3 r = math::rotation_from_euler(pose->euler_rad);
      for (std::size_t i = 0; i < kBeamCount; ++i) {
        const auto& b = beams_->beams()[i];
        if (!b.hit()) continue;
        // The sensors' own expression: with the truth for an estimate, the same points bit for bit.
        const math::Vec3 dir = (r * beam_direction_body(i)).normalized();
        const math::Vec3 p = pose->position_m + b.range_m() * dir;
        in.hits_m.emplace_back(p.x(), p.y());
        in.hit_velocities_mps.emplace_back(b.hit_velocity_mps()[0], b.hit_velocity_mps()[1]);
      }
    } else if (beams_) {
      for (const auto& b : beams_->beams()) {
        if (!b.hit()) continue;
        in.hits_m.emplace_back(b.hit_point_m()[0], b.hit_point_m()[1]);
        in.hit_velocities_mps.emplace_back(b.hit_velocity_mps()[0], b.hit_velocity_mps()[1]);
      }
    }
    AvoidanceSample out = fields_[t.vehicle].step(in, t.dt_s);
    out.tick = in.vehicle.tick;
    out.time_s = in.vehicle.time_s;
    // Beams older than the sensing timeout (sensors dead or hung) make the command blind: the
    // controller then holds position instead of flying on into what it cannot see.
    out.sensing_ok = !has_sensors_ || (beams_ && in.vehicle.time_s - beams_->time_s() <=
                                                     scenario().controller.sensing_timeout_s);
    msg::AvoidanceCommand m = to_msg(out, vehicle_id());
    command_.write(m);
  }

  const service::VehicleInput vehicle_ = vehicle_input();
  service::Input<msg::TargetState>& target_ = input<msg::TargetState>(
      service::Tick::kPrevious, service::Need::kOptional, "the direction of the vortex");
  service::Input<msg::Proximity>& beams_ = input<msg::Proximity>(
      service::Tick::kPrevious, service::Need::kOptional, "the obstacle points");
  service::Output<msg::AvoidanceCommand>& command_ =
      answer<msg::AvoidanceCommand>("each tick: its answer");
  std::vector<VortexField> fields_;  // per vehicle
  bool has_sensors_;
  static constexpr std::size_t kPosesKept = 8;
  // Per vehicle, the estimates of its last steps, the newest last.
  std::vector<std::deque<VehicleSample>> poses_;
};

}  // namespace
}  // namespace uav::avoidance

namespace uav::avoidance {
service::Factory factory() {
  return service::factory_of<AvoidanceService>("uav_avoidance", kAbout);
}
}  // namespace uav::avoidance
