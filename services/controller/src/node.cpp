#include "node.hpp"

#include "controller/follow_controller.hpp"
#include "uav/convert.hpp"
#include "uav/dds.hpp"
#include "uav/lockstep.hpp"

namespace uav::controller {

const char* kHelp =
    "uav_controller: cascaded altitude / position / attitude / yaw control and the mixer.\n"
    "  reads   vehicle/state (tick k), target/state and avoidance/command (tick k-1),\n"
    "          sim/clock (end of run)\n"
    "  writes  control/motors, control/debug, control/status (tick k), sim/ack\n"
    "  Failsafe: target late -> predict, hold, land; avoidance or beams late -> hold\n"
    "  position (controller.target_timeout, predict, hold, land_speed, sensing_timeout).\n";

namespace {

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
  d.error_body_m(to_array(out.error_heading_m));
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

}  // namespace

void run_node(const ServiceOptions& o) {
  const Scenario& s = o.scenario;
  const std::uint32_t id = s.run.vehicle_id;
  const bool lockstep = s.run.mode == TimeMode::kLockstep;
  const bool has_target = s.services.has("target");
  const bool has_avoidance = s.services.has("avoidance");
  FollowController controller(s.controller, s.vehicle);

  dds::Participant participant(o.domain, "controller", o.qos_file);
  dds::Reader<msg::SimClock> clock(participant, "control");
  dds::Reader<msg::VehicleState> state(participant, "control");
  dds::Reader<msg::TargetState> target(participant, "control");
  dds::Reader<msg::AvoidanceCommand> avoidance(participant, "control");
  dds::Writer<msg::MotorCommand> motors(participant, "control");
  dds::Writer<msg::ControlDebug> debug(participant, "telemetry");
  dds::Writer<msg::ControlStatus> status(participant, "telemetry");
  lockstep::Acknowledger ack(participant, "controller", id);

  lockstep::Readiness ready("controller", s.services);
  ready.reader(clock);
  ready.reader(state);
  ready.reader(target);
  ready.reader(avoidance);
  ready.writer(motors);
  ready.writer(debug);
  ready.writer(status);
  ready.writer(ack.writer());
  ready.wait(s.run.ready_timeout_s);
  ack.send(-1);

  std::int64_t next = 0;  // lockstep: the tick to answer next
  std::optional<msg::TargetState> last_target;
  std::optional<msg::AvoidanceCommand> last_avoidance;
  bool done = false;
  while (!done && !dds::stop_requested()) {
    std::optional<msg::VehicleState> v;
    // Lockstep: state(k), and target(k-1), avoidance(k-1) when the run has them.
    const auto inputs_ready = [&] {
      if (lockstep::has_end_marker(clock.take_all())) done = true;
      if (done) return true;
      if (lockstep) {
        if (!v) v = state.take_tick(next);
        if (!v) return false;
        if (next > 0 && has_target && !lockstep::take_input(target, last_target, next - 1)) {
          return false;
        }
        if (next > 0 && has_avoidance &&
            !lockstep::take_input(avoidance, last_avoidance, next - 1)) {
          return false;
        }
        return true;
      }
      auto all = state.take_all();
      if (all.empty()) return false;
      v = all.back();
      if (auto t = target.latest()) last_target = t;
      if (auto a = avoidance.latest()) last_avoidance = a;
      return true;
    };
    if (!dds::wait_until(inputs_ready, std::chrono::seconds(1)) || done) continue;

    Input in;
    in.vehicle = from_msg(*v);
    in.has_target = last_target.has_value();
    if (in.has_target) in.target = from_msg(*last_target);
    in.avoidance_expected = has_avoidance;
    in.has_avoidance = last_avoidance.has_value();
    if (in.has_avoidance) in.avoidance = from_msg(*last_avoidance);
    const Output out = controller.step(in, s.run.dt());
    msg::MotorCommand m = motors_msg(out, in.vehicle, id);
    msg::ControlDebug d = debug_msg(out, in.vehicle, id, s.controller.max_tilt_rad);
    msg::ControlStatus st;
    st.vehicle_id(id);
    st.tick(in.vehicle.tick);
    st.time_s(in.vehicle.time_s);
    st.stage(stage_name(out.stage));
    st.reason(out.reason);
    debug.write(d);
    status.write(st);
    motors.write(m);
    if (lockstep) {
      ack.send(next);
      ++next;
    }
  }
  lockstep::finish(o.out_dir, "controller", 2.0, motors, debug, status, ack.writer());
}

}  // namespace uav::controller
