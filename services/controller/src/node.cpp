// uav_controller: the cascaded follow controller and the mixer (report sections 2.6, 3, 4.5).
#include "controller/step.hpp"
#include "uav/convert.hpp"
#include "uav/service.hpp"

namespace uav::controller {
namespace {

const char* kAbout =
    "uav_controller: cascaded altitude / position / attitude / yaw control and the mixer.\n"
    "Failsafe: target late -> predict, hold, land; avoidance or beams late -> hold position\n"
    "(controller.target_timeout, predict, hold, land_speed, sensing_timeout). No target yet:\n"
    "holds where it is; no avoidance service in the run: avoidance is zero.\n"
    "With a tracker in the run it follows target/estimate, its failsafe acting on the track's\n"
    "age, and points the camera (body x) at the person.\n";

msg::MotorCommand motors_msg(const StepOutputs& o, std::uint32_t id) {
  msg::MotorCommand m;
  m.vehicle_id(id);
  m.tick(o.tick);
  m.time_s(o.time_s);
  m.thrust_n(o.control.thrust_n);
  return m;
}

msg::ControlDebug debug_msg(const StepOutputs& o, std::uint32_t id) {
  const Output& out = o.control;
  msg::ControlDebug d;
  d.vehicle_id(id);
  d.tick(o.tick);
  d.time_s(o.time_s);
  d.setpoint_m(to_array(out.setpoint_m));
  d.error_heading_m(to_array(out.error_heading_m));
  d.collective_thrust_n(out.collective_thrust_n);
  d.roll_cmd_rad(out.roll_cmd_rad);
  d.pitch_cmd_rad(out.pitch_cmd_rad);
  d.yaw_cmd_rad(out.yaw_cmd_rad);
  d.torque_nm(to_array(out.torque_nm));
  d.max_tilt_rad(o.max_tilt_rad);
  d.tilt_saturated(out.tilt_saturated);
  d.avoidance_weight(out.avoidance_weight);
  return d;
}

msg::ControlStatus status_msg(const StepOutputs& o, std::uint32_t id) {
  msg::ControlStatus st;
  st.vehicle_id(id);
  st.tick(o.tick);
  st.time_s(o.time_s);
  st.stage(stage_name(o.control.stage));
  st.reason(o.control.reason);
  return st;
}

class ControllerService final : public service::Service {
 public:
  explicit ControllerService(const ServiceOptions& o)
      : Service("controller", o, service::Kind::kTicking),
        steps_(per_vehicle<Step>([this](std::size_t i) { return Step(scenario(), i); })) {}

 private:
  void step(const service::TickInfo& t) override {
    const std::uint32_t id = vehicle_id();
    StepInputs in;
    in.vehicle = vehicle_.sample();
    if (track_ && *track_) in.track = from_msg(**track_);
    if (target_ && *target_) in.target = from_msg(**target_);
    if (avoidance_) in.avoidance = from_msg(*avoidance_);
    const StepOutputs out = steps_[t.vehicle].step(in, t);
    msg::MotorCommand m = motors_msg(out, id);
    msg::ControlDebug d = debug_msg(out, id);
    msg::ControlStatus st = status_msg(out, id);
    debug_.write(d);
    status_.write(st);
    motors_.write(m);
  }

  const service::VehicleInput vehicle_ = vehicle_input();
  const bool tracked_ = scenario().services.has("tracker");
  service::Input<msg::TargetTrack>* track_ =
      input_if<msg::TargetTrack>(tracked_, service::Tick::kPrevious, service::Need::kRequired,
                                 "one tick of latency; runs with a tracker");
  service::Input<msg::TargetState>* target_ =
      input_if<msg::TargetState>(!tracked_, service::Tick::kPrevious, service::Need::kOptional,
                                 "one tick of latency; runs without a tracker");
  service::Input<msg::AvoidanceCommand>& avoidance_ = input<msg::AvoidanceCommand>(
      service::Tick::kPrevious, service::Need::kOptional, "one tick of latency");
  service::Output<msg::ControlDebug>& debug_ = output<msg::ControlDebug>("each tick");
  service::Output<msg::ControlStatus>& status_ = output<msg::ControlStatus>("each tick");
  service::Output<msg::MotorCommand>& motors_ =
      answer<msg::MotorCommand>("each tick, last: its answer");
  std::vector<Step> steps_;  // per vehicle
};

}  // namespace
}  // namespace uav::controller

namespace uav::controller {
service::Factory factory() {
  return service::factory_of<ControllerService>("uav_controller", kAbout);
}
}  // namespace uav::controller
