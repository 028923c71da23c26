// uav_controller: the cascaded follow controller and the mixer (report sections 2.6, 3, 4.5).
#include "controller/follow_controller.hpp"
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

msg::MotorCommand motors_msg(const Output& out, const VehicleSample& v, std::uint32_t id) {
  msg::MotorCommand m;
  m.vehicle_id(id);
  m.tick(v.tick);
  m.time_s(v.time_s);
  m.thrust_n(out.thrust_n);
  return m;
}

msg::ControlDebug debug_msg(const Output& out, const VehicleSample& v, std::uint32_t id,
                            double max_tilt) {
  msg::ControlDebug d;
  d.vehicle_id(id);
  d.tick(v.tick);
  d.time_s(v.time_s);
  d.setpoint_m(to_array(out.setpoint_m));
  d.error_heading_m(to_array(out.error_heading_m));
  d.collective_thrust_n(out.collective_thrust_n);
  d.roll_cmd_rad(out.roll_cmd_rad);
  d.pitch_cmd_rad(out.pitch_cmd_rad);
  d.yaw_cmd_rad(out.yaw_cmd_rad);
  d.torque_nm(to_array(out.torque_nm));
  d.max_tilt_rad(max_tilt);
  d.tilt_saturated(out.tilt_saturated);
  d.avoidance_weight(out.avoidance_weight);
  return d;
}

class ControllerService final : public service::Service {
 public:
  explicit ControllerService(const ServiceOptions& o)
      : Service("controller", o, service::Kind::kTicking),
        controllers_(per_vehicle<FollowController>([this](std::size_t i) {
          return FollowController(scenario().controller_of(i), scenario().vehicle_of(i));
        })),
        has_avoidance_(scenario().services.has("avoidance")) {}

 private:
  void step(const service::TickInfo& t) override {
    const std::uint32_t id = vehicle_id();
    Input in;
    // The estimate when the run has an estimator (it knows nothing of the motors: the truth's
    // motors_cut and command_tick stay unknown to the controller), else the truth.
    in.vehicle = vehicle_.sample();
    if (track_) {
      // The tracker's person: a target once it has a track at all; stale as its detections.
      const msg::TargetTrack* k = track_->get();
      in.has_target = k != nullptr && k->initialised();
      if (in.has_target) {
        in.target = target_of(from_msg(*k));
        in.target_seen_s = k->last_detection_s();
      }
    } else {
      in.has_target = static_cast<bool>(*target_);
      if (in.has_target) in.target = from_msg(**target_);
    }
    in.avoidance_expected = has_avoidance_;
    in.has_avoidance = static_cast<bool>(avoidance_);
    if (in.has_avoidance) in.avoidance = from_msg(*avoidance_);
    const Output out = controllers_[t.vehicle].step(in, t.dt_s);
    msg::MotorCommand m = motors_msg(out, in.vehicle, id);
    msg::ControlDebug d = debug_msg(out, in.vehicle, id, scenario().controller.max_tilt_rad);
    msg::ControlStatus st;
    st.vehicle_id(id);
    st.tick(in.vehicle.tick);
    st.time_s(in.vehicle.time_s);
    st.stage(stage_name(out.stage));
    st.reason(out.reason);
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
  std::vector<FollowController> controllers_;  // per vehicle
  bool has_avoidance_;
};

}  // namespace
}  // namespace uav::controller

namespace uav::controller {
service::Factory factory() {
  return service::factory_of<ControllerService>("uav_controller", kAbout);
}
}  // namespace uav::controller
