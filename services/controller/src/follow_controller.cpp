#include "controller/follow_controller.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "uav/follow.hpp"

namespace uav::controller {
namespace {

// Largest s in [0, 1] with lower <= base + s * slope <= upper for every rotor, or nullopt when
// even s = 0 does not fit (tolerance covers the rounding of A^-1).
std::optional<double> largest_fitting_scale(const Eigen::Vector4d& base,
                                            const Eigen::Vector4d& slope, double lower,
                                            double upper) {
  constexpr double kTolerance = 1e-12;
  double scale = 1.0;
  for (int i = 0; i < 4; ++i) {
    if (base[i] < lower - kTolerance || base[i] > upper + kTolerance) return std::nullopt;
    const double full = base[i] + slope[i];
    if (full > upper) scale = std::min(scale, (upper - base[i]) / slope[i]);
    if (full < lower) scale = std::min(scale, (lower - base[i]) / slope[i]);
  }
  return std::max(scale, 0.0);
}

}  // namespace

Mixer::Mixer(const VehicleConfig& vehicle)
    : allocation_(RotorGeometry::x_configuration(vehicle.arm_length_m)
                      .allocation(vehicle.torque_per_thrust_m())),
      inverse_(allocation_.inverse()),
      max_motor_thrust_n_(vehicle.max_motor_thrust_n) {}

MotorThrusts Mixer::mix(double collective_n, const math::Vec3& torque_nm) const {
  const double max_thrust = max_motor_thrust_n_;
  const double collective = std::clamp(collective_n, 0.0, 4.0 * max_thrust);
  // Thrusts are affine in each wrench component: split them so each can be scaled alone.
  const Eigen::Vector4d from_collective = inverse_.col(0) * collective;
  const Eigen::Vector4d from_roll_pitch =
      inverse_.col(1) * torque_nm.x() + inverse_.col(2) * torque_nm.y();
  const Eigen::Vector4d from_yaw = inverse_.col(3) * torque_nm.z();

  Eigen::Vector4d thrust;
  const auto yaw_scale =
      largest_fitting_scale(from_collective + from_roll_pitch, from_yaw, 0.0, max_thrust);
  if (yaw_scale) {
    thrust = from_collective + from_roll_pitch + *yaw_scale * from_yaw;
  } else {
    // Yaw dropped entirely. Roll/pitch thrusts sum to zero, so their spread must fit in the rotor
    // range; then shift the (uniform) collective share just enough to bring them inside it.
    const double spread = from_roll_pitch.maxCoeff() - from_roll_pitch.minCoeff();
    const double roll_pitch_scale = spread > max_thrust ? max_thrust / spread : 1.0;
    const Eigen::Vector4d differential = roll_pitch_scale * from_roll_pitch;
    const double share = std::clamp(collective / 4.0, -differential.minCoeff(),
                                    max_thrust - differential.maxCoeff());
    thrust = Eigen::Vector4d::Constant(share) + differential;
  }
  MotorThrusts out;
  for (int i = 0; i < 4; ++i) out[i] = std::clamp(thrust[i], 0.0, max_thrust);
  return out;
}

Eigen::Vector4d Mixer::wrench(const MotorThrusts& thrust_n) const {
  return allocation_ * Eigen::Vector4d(thrust_n[0], thrust_n[1], thrust_n[2], thrust_n[3]);
}

FollowController::FollowController(const ControllerConfig& config, const VehicleConfig& vehicle)
    : config_(config), vehicle_(vehicle), mixer_(vehicle) {}

void FollowController::reset() {
  altitude_integral_ = 0.0;
  hold_.reset();
  trail_.clear();
  stage_ = Stage::kWait;
  stage_since_s_ = 0.0;
  started_ = false;
  recovering_ = false;
  landed_ = false;
}

const char* stage_name(Stage stage) {
  switch (stage) {
    case Stage::kWait:
      return "wait";
    case Stage::kFollow:
      return "follow";
    case Stage::kPredict:
      return "predict";
    case Stage::kHold:
      return "hold";
    case Stage::kLand:
      return "land";
    case Stage::kBlindHold:
      return "blind_hold";
  }
  return "?";
}

Stage FollowController::choose_stage(const Input& in, const char** reason) const {
  const double now = in.vehicle.time_s;
  if (in.avoidance_expected) {
    if (!in.has_avoidance) {
      *reason = "no avoidance command yet";
      return Stage::kBlindHold;
    }
    if (now - in.avoidance.time_s > config_.sensing_timeout_s) {
      *reason = "avoidance/command is late (avoidance lost)";
      return Stage::kBlindHold;
    }
    if (!in.avoidance.sensing_ok) {
      *reason = "the beams behind avoidance/command are late (sensors lost)";
      return Stage::kBlindHold;
    }
  }
  if (!in.has_target) {
    *reason = "no target yet";
    return Stage::kWait;
  }
  const double age = now - in.target_seen_s.value_or(in.target.time_s);
  if (age <= config_.target_timeout_s) {
    *reason = "";
    return Stage::kFollow;
  }
  *reason = in.target_seen_s ? "no detection of the person (track lost)"
                             : "target/state is late (target lost)";
  if (age <= config_.target_timeout_s + config_.predict_s) return Stage::kPredict;
  if (age <= config_.target_timeout_s + config_.predict_s + config_.hold_s) return Stage::kHold;
  return Stage::kLand;
}

namespace {
constexpr double kLookMinDistance_m = 0.3;  // nearer, the direction to the person is noise
constexpr double kTrailSpacing_m = 0.02;    // crumbs of the walked path
constexpr double kTrailJump_m = 5.0;        // a target that jumps this far starts a new trail
constexpr double kTrailKeep_m = 2.0;        // history kept beyond the follow distance
}  // namespace

FollowController::TrailPoint FollowController::trail_point(const TargetSample& t) {
  const math::Vec2 p = t.position_m.head<2>();
  const double d = config_.follow_distance_m;
  const math::Vec2 heading(std::cos(t.yaw_rad), std::sin(t.yaw_rad));
  if (trail_.empty() || (p - trail_.back()).norm() > kTrailJump_m) {
    // Before the person has walked d_f, the trail starts behind them along their heading.
    trail_.clear();
    trail_.push_back(p - (d + kTrailKeep_m) * heading);
    trail_.push_back(p);
  } else if ((p - trail_.back()).norm() >= kTrailSpacing_m) {
    trail_.push_back(p);
  }
  while (trail_.size() > 2 && (trail_[1] - p).norm() > d + kTrailKeep_m) trail_.pop_front();
  // From the newest crumb back: the first segment that leaves the circle of radius d around p.
  math::Vec2 newer = p;
  for (auto it = trail_.rbegin(); it != trail_.rend(); ++it) {
    const math::Vec2 older = *it;
    if ((older - p).norm() >= d) {
      // |newer + s (older - newer) - p| = d with s in [0, 1]: the outer root of a quadratic.
      const math::Vec2 a = newer - p, b = older - newer;
      const double qa = b.squaredNorm(), qb = 2.0 * a.dot(b), qc = a.squaredNorm() - d * d;
      const double s =
          qa > 0.0 ? (-qb + std::sqrt(std::max(0.0, qb * qb - 4 * qa * qc))) / (2 * qa) : 1.0;
      const math::Vec2 direction = qa > 0.0 ? math::Vec2(-b / std::sqrt(qa)) : heading;
      return {newer + std::clamp(s, 0.0, 1.0) * b, direction};
    }
    newer = older;
  }
  return {trail_.front(), heading};
}

Output FollowController::step(const Input& in, double dt_s) {
  const VehicleSample& v = in.vehicle;
  const double g = math::kGravity;
  const double roll = v.euler_rad.x();
  const double pitch = v.euler_rad.y();
  const double yaw = v.euler_rad.z();
  Output out;

  // --- Setpoint (section 2.6) and its velocity -------------------------------------------------
  math::Vec3 setpoint;
  math::Vec3 setpoint_velocity = math::Vec3::Zero();
  double yaw_setpoint;
  double yaw_rate_setpoint = 0.0;
  const char* reason = "";
  const Stage stage = choose_stage(in, &reason);
  // Attitude first: a vehicle tilted past max_tilt + margin is levelled before anything else.
  const double tilt = std::acos(std::clamp(std::cos(roll) * std::cos(pitch), -1.0, 1.0));
  const bool was_recovering = recovering_;
  if (tilt > config_.max_tilt_rad + kRecoveryMarginRad) recovering_ = true;
  if (tilt <= config_.max_tilt_rad) recovering_ = false;
  if (was_recovering && !recovering_) started_ = false;  // resume from where the vehicle is
  if (!started_ || stage != stage_) {
    landed_ = false;
    // A change of stage starts from where the setpoint was, so the tilt command has no step.
    blend_from_ = started_ ? last_setpoint_ : v.position_m;
    blend_from_velocity_ = started_ ? last_setpoint_velocity_ : v.velocity_mps;
    // A first tick (a start, a restart, the end of a recovery) brakes a climb or a fall at once:
    // no tilt step hangs on the vertical, and a falling vehicle must not be told to keep falling.
    if (!started_) blend_from_velocity_.z() = 0.0;
    stage_since_s_ = v.time_s;
    if (stage == Stage::kHold || stage == Stage::kLand || stage == Stage::kBlindHold ||
        stage == Stage::kWait) {
      // Hold where a vehicle braking evenly over the blend stops, p + v resume_s / 2
      // horizontally (where it was, it would overshoot), never below 0.5 m unless landing; the
      // blend below moves the setpoint there smoothly.
      math::Vec3 p = v.position_m;
      if (started_) p.head<2>() += 0.5 * config_.resume_s * v.velocity_mps.head<2>();
      if (stage != Stage::kLand) p.z() = std::max(p.z(), kMinHoldAltitude);
      if (stage != Stage::kLand || !hold_) hold_ = Hold{p, yaw};
    }
    stage_ = stage;
    started_ = true;
  }
  out.stage = stage;
  out.reason = reason;
  const bool following = stage == Stage::kFollow || stage == Stage::kPredict;
  // Predict: the last target sample moved on by its own velocity and yaw rate.
  TargetSample predicted = in.target;
  if (stage == Stage::kPredict) {
    const double age = v.time_s - in.target.time_s;
    predicted.position_m += age * in.target.velocity_mps;
    predicted.yaw_rad = math::wrap_angle(in.target.yaw_rad + age * in.target.yaw_rate_radps);
  }
  // A tracked person: the camera (the body x axis) looks at the track.
  const math::Vec2 to_person = predicted.position_m.head<2>() - v.position_m.head<2>();
  const bool look = following && in.target_seen_s && to_person.norm() > kLookMinDistance_m;
  if (following && config_.setpoint == ControllerConfig::Setpoint::kTrail) {
    hold_.reset();
    const TargetSample& t = predicted;
    TrailPoint point = trail_point(t);
    // A formation's place: lateral_offset_m to the left of the walked path there.
    const double l = config_.lateral_offset_m;
    if (l != 0.0) point.position_m += l * math::Vec2(-point.direction.y(), point.direction.x());
    setpoint =
        math::Vec3(point.position_m.x(), point.position_m.y(), t.position_m.z() + config_.height_m);
    // Face the person: on a straight walk this is the target's heading, as in the report.
    const math::Vec2 to_target = t.position_m.head<2>() - point.position_m;
    yaw_setpoint = to_target.norm() > 1e-6 ? std::atan2(to_target.y(), to_target.x()) : t.yaw_rad;
    if (config_.velocity_feedforward) {
      // The trail point slides along the path at the person's speed.
      const double speed = t.velocity_mps.head<2>().norm();
      setpoint_velocity = math::Vec3(speed * point.direction.x(), speed * point.direction.y(), 0.0);
      yaw_rate_setpoint = t.yaw_rate_radps;
    }
    if (look) yaw_setpoint = std::atan2(to_person.y(), to_person.x());
  } else if (following) {
    hold_.reset();
    trail_.clear();
    const TargetSample& t = predicted;
    setpoint = follow_point(t, follow_offset(config_));
    yaw_setpoint = t.yaw_rad;
    if (config_.velocity_feedforward) {
      setpoint_velocity = follow_point_velocity(t, follow_offset(config_));
      yaw_rate_setpoint = t.yaw_rate_radps;
    }
    if (look) yaw_setpoint = std::atan2(to_person.y(), to_person.x());
  } else {
    if (!hold_) hold_ = Hold{v.position_m, yaw};
    setpoint = hold_->position_m;
    yaw_setpoint = hold_->yaw_rad;
    if (stage == Stage::kLand) {
      // Down at land_speed to the ground (z = 0), then stay there.
      // Down at land_speed to the ground (the centre of mass at gear height), then idle.
      const double ground = vehicle_.gear_height_m;
      const double down = config_.land_speed_mps * (v.time_s - stage_since_s_);
      setpoint.z() = std::max(ground, hold_->position_m.z() - down);
      setpoint_velocity.z() = setpoint.z() > ground ? -config_.land_speed_mps : 0.0;
      if (v.position_m.z() < ground + kLandedM && v.velocity_mps.norm() < kLandedSpeedMps) {
        landed_ = true;
      }
    }
  }
  // Blend from the setpoint at the change of stage over resume_s (smoothstep: no step in the
  // setpoint, its velocity or the tilt command).
  if (config_.resume_s > 0.0) {
    const double x = std::clamp((v.time_s - stage_since_s_) / config_.resume_s, 0.0, 1.0);
    const double a = x * x * (3.0 - 2.0 * x);
    setpoint = blend_from_ + a * (setpoint - blend_from_);
    setpoint_velocity = blend_from_velocity_ + a * (setpoint_velocity - blend_from_velocity_);
  }
  last_setpoint_ = setpoint;
  last_setpoint_velocity_ = setpoint_velocity;
  out.setpoint_m = setpoint;
  out.yaw_cmd_rad = yaw_setpoint;

  if (recovering_) return recover(v, out);
  if (landed_) {
    out.reason = "landed";
    out.setpoint_m = v.position_m;
    return out;  // zero thrust: the motors idle on the ground
  }

  // --- Altitude (section 3.1) -----------------------------------------------------------------
  const double error_z = setpoint.z() - v.position_m.z();
  const double velocity_error_z = setpoint_velocity.z() - v.velocity_mps.z();
  if (!v.motors_cut && dt_s > 0.0) {
    // Integrand e_z + (kv / kp) e_z_dot, not e_z alone: the integral then stores nothing while
    // the PD part settles a step (no overshoot, no slow tail); at rest it is the report's int(e).
    const double lead_s =
        config_.altitude_kp > 0.0 ? config_.altitude_kv / config_.altitude_kp : 0.0;
    altitude_integral_ =
        std::clamp(altitude_integral_ + (error_z + lead_s * velocity_error_z) * dt_s,
                   -config_.altitude_integral_limit, config_.altitude_integral_limit);
  }
  const double specific_thrust = g + config_.altitude_kp * error_z +
                                 config_.altitude_ki * altitude_integral_ +
                                 config_.altitude_kv * velocity_error_z;
  const double tilt_cosine = std::max(std::cos(roll) * std::cos(pitch), kMinTiltCosine);
  out.collective_thrust_n = std::clamp(vehicle_.mass_kg * specific_thrust / tilt_cosine, 0.0,
                                       4.0 * vehicle_.max_motor_thrust_n);

  // --- Horizontal (sections 3.3, 4.5) ---------------------------------------------------------
  const math::Vec2 error = math::world_to_heading(
      yaw, math::Vec2(setpoint.x() - v.position_m.x(), setpoint.y() - v.position_m.y()));
  const math::Vec2 velocity_error =
      math::world_to_heading(yaw, setpoint_velocity.head<2>() - v.velocity_mps.head<2>());
  math::Vec2 accel = config_.position_kp * error + config_.position_kd * velocity_error;
  // A stale avoidance command is never applied (blind_hold holds position instead).
  if (in.has_avoidance && stage != Stage::kBlindHold) {
    const double w = std::clamp(in.avoidance.blend_weight, 0.0, 1.0);
    accel *= 1.0 - config_.tracking_attenuation * w;
    accel += config_.avoidance_accel_gain * math::world_to_heading(yaw, in.avoidance.force);
    out.avoidance_weight = w;
  }
  out.error_heading_m = error;
  out.accel_heading_mps2 = accel;

  const double max_tilt = config_.max_tilt_rad;
  const double pitch_cmd = std::clamp(std::atan(accel.x() / g), -max_tilt, max_tilt);
  const double roll_cmd =
      std::clamp(-std::atan(accel.y() * std::cos(pitch_cmd) / g), -max_tilt, max_tilt);
  out.pitch_cmd_rad = pitch_cmd;
  out.roll_cmd_rad = roll_cmd;
  out.tilt_saturated = std::abs(pitch_cmd) >= max_tilt || std::abs(roll_cmd) >= max_tilt;

  // --- Attitude (section 3.4) and yaw (section 3.2) -------------------------------------------
  const math::Vec3& rates = v.body_rates_radps;
  const double roll_accel =
      config_.attitude_kp * (roll_cmd - roll) - config_.attitude_kd * rates.x();
  const double pitch_accel =
      config_.attitude_kp * (pitch_cmd - pitch) - config_.attitude_kd * rates.y();
  const double yaw_accel = std::clamp(config_.yaw_kp * math::wrap_angle(yaw_setpoint - yaw) +
                                          config_.yaw_kd * (yaw_rate_setpoint - rates.z()),
                                      -config_.max_yaw_accel, config_.max_yaw_accel);
  // Euler's equation J w_dot + w x J w = tau: adding w x J w makes the PD set w_dot itself.
  const math::Vec3 inertia(vehicle_.inertia_kgm2[0], vehicle_.inertia_kgm2[1],
                           vehicle_.inertia_kgm2[2]);
  const math::Vec3 angular_accel(roll_accel, pitch_accel, yaw_accel);
  out.torque_nm = inertia.cwiseProduct(angular_accel) + rates.cross(inertia.cwiseProduct(rates));

  // --- Mixer (section 2.4) --------------------------------------------------------------------
  out.thrust_n = mixer_.mix(out.collective_thrust_n, out.torque_nm);
  return out;
}

Output FollowController::recover(const VehicleSample& v, Output out) const {
  out.reason = "recovering attitude";
  const math::Mat3 r = math::rotation_from_euler(v.euler_rad);
  const math::Mat3 r_d = Eigen::AngleAxisd(v.euler_rad.z(), math::Vec3::UnitZ()).toRotationMatrix();
  const math::Mat3 e = 0.5 * (r_d.transpose() * r - r.transpose() * r_d);
  const math::Vec3 e_r(e(2, 1), e(0, 2), e(1, 0));
  const math::Vec3& w = v.body_rates_radps;
  const math::Vec3 inertia(vehicle_.inertia_kgm2[0], vehicle_.inertia_kgm2[1],
                           vehicle_.inertia_kgm2[2]);
  const math::Vec3 angular_accel = -config_.attitude_kp * e_r - config_.attitude_kd * w;
  out.torque_nm = inertia.cwiseProduct(angular_accel) + w.cross(inertia.cwiseProduct(w));
  const double up = r(2, 2);  // cos(tilt): body z against world z
  out.collective_thrust_n = std::max(0.0, vehicle_.mass_kg * math::kGravity * up);
  out.roll_cmd_rad = 0.0;
  out.pitch_cmd_rad = 0.0;
  out.yaw_cmd_rad = v.euler_rad.z();
  out.setpoint_m = v.position_m;
  out.thrust_n = mixer_.mix(out.collective_thrust_n, out.torque_nm);
  return out;
}

}  // namespace uav::controller
