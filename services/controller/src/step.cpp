#include "controller/step.hpp"

namespace uav::controller {

Step::Step(const Scenario& s, std::size_t vehicle)
    : controller_(s.controller_of(vehicle), s.vehicle_of(vehicle)),
      tracked_(s.services.has("tracker")),
      has_avoidance_(s.services.has("avoidance")),
      max_tilt_rad_(s.controller.max_tilt_rad) {}

StepOutputs Step::step(const StepInputs& inputs, const TickInfo& t) {
  Input in;
  // The estimate when the run has an estimator (it knows nothing of the motors: the truth's
  // motors_cut and command_tick stay unknown to the controller), else the truth.
  in.vehicle = inputs.vehicle;
  if (tracked_) {
    // The tracker's person: a target once it has a track at all; stale as its detections.
    in.has_target = inputs.track && inputs.track->initialised;
    if (in.has_target) {
      in.target = target_of(*inputs.track);
      in.target_seen_s = inputs.track->last_detection_s;
    }
  } else {
    in.has_target = inputs.target.has_value();
    if (in.has_target) in.target = *inputs.target;
  }
  in.avoidance_expected = has_avoidance_;
  in.has_avoidance = inputs.avoidance.has_value();
  if (in.has_avoidance) in.avoidance = *inputs.avoidance;
  StepOutputs out;
  out.tick = in.vehicle.tick;
  out.time_s = in.vehicle.time_s;
  out.control = controller_.step(in, t.dt_s);
  out.max_tilt_rad = max_tilt_rad_;
  return out;
}

}  // namespace uav::controller
