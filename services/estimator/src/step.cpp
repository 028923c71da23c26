#include "estimator/step.hpp"

#include "uav/math.hpp"

namespace uav::estimator {

Step::Step(const Scenario& s, std::size_t vehicle)
    : config_(EkfConfig::from(s.sensors, s.estimator)) {
  // The declared start pose (the vehicle on its pad), off by the configured error.
  const VehicleSpec v = s.vehicle_spec(vehicle);
  const auto& error = s.estimator.initial_position_error_m;
  initial_.position_m =
      math::Vec3(v.initial_position_m[0], v.initial_position_m[1], v.initial_position_m[2]) +
      math::Vec3(error[0], error[1], error[2]);
  initial_.euler_rad = math::Vec3(0.0, 0.0, v.initial_yaw_rad);
}

StepOutputs Step::step(const StepInputs& in, const TickInfo&) {
  ImuMeasurement imu;
  imu.time_s = in.imu.time_s;
  imu.dt_s = in.imu.dt_s;
  imu.accel_mps2 = in.imu.accel_mps2;
  imu.gyro_radps = in.imu.gyro_radps;
  if (!ekf_) {
    InitialState init = initial_;
    init.time_s = imu.time_s;
    ekf_.emplace(config_, init);
  }
  ekf_->predict(imu);
  if (in.fix && in.fix->tick != last_fix_tick_) {
    last_fix_tick_ = in.fix->tick;
    PositionMeasurement f;
    f.time_s = in.fix->measurement_time_s;
    f.position_m = in.fix->position_m;
    f.sigma_m = in.fix->sigma_m;
    ekf_->update_position(f);
  }
  if (in.altimeter && in.altimeter->tick != last_altimeter_tick_) {
    last_altimeter_tick_ = in.altimeter->tick;
    AltitudeMeasurement h;
    h.time_s = in.altimeter->measurement_time_s;
    h.height_m = in.altimeter->height_m;
    h.sigma_m = in.altimeter->sigma_m;
    ekf_->update_altitude(h);
  }
  const Estimate e = ekf_->estimate();
  const Counters& c = ekf_->counters();
  EstimateSample out;
  out.tick = in.imu.tick;
  out.time_s = in.imu.time_s;
  out.position_m = e.position_m;
  out.velocity_mps = e.velocity_mps;
  out.euler_rad = e.euler_rad;
  out.body_rates_radps = e.body_rates_radps;
  out.euler_rates_radps = math::euler_rates_matrix(e.euler_rad) * e.body_rates_radps;
  out.accel_bias_mps2 = e.accel_bias_mps2;
  out.gyro_bias_radps = e.gyro_bias_radps;
  for (int i = 0; i < 9; ++i) {
    for (int j = 0; j < 9; ++j) out.covariance[9 * i + j] = e.covariance(i, j);
  }
  out.fixes_accepted = static_cast<std::uint32_t>(c.fixes_accepted);
  out.fixes_rejected = static_cast<std::uint32_t>(c.fixes_gated + c.fixes_out_of_window);
  out.fix_nis = e.last_fix_nis;
  return out;
}

StepOutputs TruthStep::step(const VehicleSample& v, const TickInfo&) {
  EstimateSample out;
  out.tick = v.tick;
  out.time_s = v.time_s;
  out.position_m = v.position_m;
  out.velocity_mps = v.velocity_mps;
  out.euler_rad = v.euler_rad;
  out.body_rates_radps = v.body_rates_radps;
  out.euler_rates_radps = v.euler_rates_radps;
  return out;
}

}  // namespace uav::estimator
