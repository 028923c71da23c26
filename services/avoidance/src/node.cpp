// uav_avoidance: the vortex field and its heuristics (report section 4) over the beams' hits.
#include <vector>

#include "avoidance/step.hpp"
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
        steps_(per_vehicle<Step>([this](std::size_t i) { return Step(scenario(), i); })) {}

 private:
  void step(const service::TickInfo& t) override {
    StepInputs in;
    in.vehicle = vehicle_.sample();
    if (target_) in.target = from_msg(*target_);
    if (beams_) in.beams = from_msg(*beams_);
    msg::AvoidanceCommand m = to_msg(steps_[t.vehicle].step(in, t), vehicle_id());
    command_.write(m);
  }

  const service::VehicleInput vehicle_ = vehicle_input();
  service::Input<msg::TargetState>& target_ = input<msg::TargetState>(
      service::Tick::kPrevious, service::Need::kOptional, "the direction of the vortex");
  service::Input<msg::Proximity>& beams_ = input<msg::Proximity>(
      service::Tick::kPrevious, service::Need::kOptional, "the obstacle points");
  service::Output<msg::AvoidanceCommand>& command_ =
      answer<msg::AvoidanceCommand>("each tick: its answer");
  std::vector<Step> steps_;  // per vehicle
};

}  // namespace
}  // namespace uav::avoidance

namespace uav::avoidance {
service::Factory factory() {
  return service::factory_of<AvoidanceService>("uav_avoidance", kAbout);
}
}  // namespace uav::avoidance
