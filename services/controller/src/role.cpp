// The controller role, declared once (uav/roles.hpp): what the registry, the topic table, the
// scenario and the tools know of it.
#include "uav/roles.hpp"
#include "uav/scenario.hpp"

namespace uav::controller {
namespace {

Schema schema(ControllerConfig& c) {
  Schema s("controller");
  s.number("rate_hz", &c.rate_hz, 0.0, 1000.0, "Hz",
           "its tick rate: 0 is run.rate_hz; else run.rate_hz must be a multiple of it");
  s.number("follow_distance", &c.follow_distance_m, 0.0, 20.0, "m",
           "d_f: desired distance behind the target (section 2.6)")
      .number("height", &c.height_m, 0.2, 50.0, "m", "h: height above the target's ground point")
      .number("lateral_offset", &c.lateral_offset_m, -20.0, 20.0, "m",
              "offset to the left (trail: of the walked path there)")
      .choice("setpoint", &c.setpoint,
              {{"heading", ControllerConfig::Setpoint::kHeading},
               {"trail", ControllerConfig::Setpoint::kTrail}},
              "heading: d_f behind along the target's heading (report 2.6); trail: on the "
              "target's walked path, d_f behind it")
      .number("altitude_kp", &c.altitude_kp, 0.0, 1000.0, "1/s^2", "altitude proportional gain")
      .number("altitude_ki", &c.altitude_ki, 0.0, 1000.0, "1/s^3", "altitude integral gain")
      .number("altitude_kv", &c.altitude_kv, 0.0, 1000.0, "1/s", "vertical velocity feedback")
      .number("altitude_integral_limit", &c.altitude_integral_limit, 0.0, 100.0, "m s",
              "clamp of the altitude integral")
      .number("position_kp", &c.position_kp, 0.0, 1000.0, "1/s^2", "horizontal position gain")
      .number("position_kd", &c.position_kd, 0.0, 1000.0, "1/s", "horizontal velocity gain")
      .flag("velocity_feedforward", &c.velocity_feedforward,
            "feed the setpoint's velocity forward (the report's law has none)")
      .number("max_tilt", &c.max_tilt_rad, 0.01, 1.2, "rad", "roll/pitch command saturation")
      .number("attitude_kp", &c.attitude_kp, 0.0, 1e5, "1/s^2", "roll/pitch proportional gain")
      .number("attitude_kd", &c.attitude_kd, 0.0, 1e4, "1/s", "roll/pitch rate damping")
      .number("yaw_kp", &c.yaw_kp, 0.0, 1e4, "1/s^2", "heading proportional gain")
      .number("yaw_kd", &c.yaw_kd, 0.0, 1e4, "1/s", "yaw rate damping")
      .number("max_yaw_accel", &c.max_yaw_accel, 0.1, 1e4, "rad/s^2", "yaw command clamp")
      .number("tracking_attenuation", &c.tracking_attenuation, 0.0, 1.0, "",
              "k_w: tracking scaled by (1 - k_w w) (section 4.5)")
      .number("avoidance_accel_gain", &c.avoidance_accel_gain, 0.0, 100.0, "m/s^2",
              "acceleration per unit of avoidance force")
      .number("target_timeout", &c.target_timeout_s, 0.001, 60.0, "s",
              "failsafe: no target sample for this long = target lost")
      .number("predict", &c.predict_s, 0.0, 60.0, "s",
              "failsafe T1: follow the lost target's predicted motion this long")
      .number("hold", &c.hold_s, 0.0, 600.0, "s", "failsafe T2: then hold position this long")
      .number("land_speed", &c.land_speed_mps, 0.05, 5.0, "m/s", "failsafe: then land at this")
      .number("sensing_timeout", &c.sensing_timeout_s, 0.001, 60.0, "s",
              "failsafe: avoidance or beams older than this = blind, hold position")
      .number("resume", &c.resume_s, 0.0, 10.0, "s",
              "failsafe: setpoint blend time on every change of stage");
  return s;
}

}  // namespace

roles::Role role() {
  roles::Role r;
  r.name = "controller";
  r.executables = {"uav_controller"};
  r.required = true;
  r.answers_ticks = true;
  r.control_path = true;
  r.start_order = 80;
  r.meaning = "cascaded follow controller and mixer";
  r.topics = {
      roles::ack_row("sim/ack/controller", "the controller's lockstep answers"),
      {"control/motors", "uav::msg::MotorCommand", "control", "watched", "record", false,
       "the four rotor thrusts"},
      {"control/debug", "uav::msg::ControlDebug", "telemetry", "telemetry", "record", false,
       "setpoint, errors, attitude commands, torques"},
      {"control/status", "uav::msg::ControlStatus", "telemetry", "telemetry", "record", false,
       "the failsafe stage and why"},
  };
  r.sections = {roles::typed_section("controller", &Scenario::controller, schema)};
  return r;
}

}  // namespace uav::controller
