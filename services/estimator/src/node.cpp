// uav_estimator: the error-state EKF (estimator/ekf.hpp) over sensors/imu, sensors/position and
// sensors/altimeter, publishing vehicle/estimate each step. uav_estimator_truth: the same role
// played by the truth (vehicle/state passed through with a zero covariance), which reproduces a
// run without an estimator: the swap test.
#include <cmath>
#include <optional>

#include "estimator/ekf.hpp"
#include "uav/convert.hpp"
#include "uav/service.hpp"

namespace uav::estimator {
namespace {

const char* kAbout =
    "uav_estimator: an error-state EKF fusing the IMU (every step), the delayed position fix\n"
    "and the altimeter into vehicle/estimate: position, velocity, attitude, biases and the\n"
    "covariance. The controller and avoidance fly on it when the run has an estimator.\n"
    "Its noises are the sensors section's; gates, initial uncertainty and the history of\n"
    "delayed fusion are the estimator section's.\n";

const char* kTruthAbout =
    "uav_estimator_truth: plays the estimator with the truth, vehicle/state passed through\n"
    "as vehicle/estimate (covariance zero): a run with it flies as one without an estimator.\n";

std::uint32_t sample_period(double run_rate_hz, double rate_hz) {
  return rate_hz > 0.0 ? static_cast<std::uint32_t>(std::llround(run_rate_hz / rate_hz)) : 0;
}

class EstimatorService final : public service::Service {
 public:
  explicit EstimatorService(const ServiceOptions& o)
      : Service("estimator", o, service::Kind::kTicking),
        config_(EkfConfig::from(scenario().sensors, scenario().estimator)) {
    const Scenario& s = scenario();
    fix_.set_period_ticks(sample_period(s.run.rate_hz, s.sensors.position_rate_hz));
    if (altimeter_) {
      altimeter_->set_period_ticks(sample_period(s.run.rate_hz, s.sensors.altimeter_rate_hz));
    }
  }

 private:
  void step(const service::TickInfo& t) override {
    Filter& filter = filters_[t.vehicle];
    std::optional<Ekf>& ekf_ = filter.ekf;
    const msg::ImuSample& m = *imu_;
    ImuMeasurement imu;
    imu.time_s = m.time_s();
    imu.dt_s = m.dt_s();
    imu.accel_mps2 = to_vec(m.accel_mps2());
    imu.gyro_radps = to_vec(m.gyro_radps());
    if (!ekf_) {
      // The declared start pose (the vehicle on its pad), off by the configured error.
      const Scenario& s = scenario();
      InitialState init;
      init.time_s = imu.time_s;
      const VehicleSpec v = s.vehicle_spec(t.vehicle);
      init.position_m = to_vec(v.initial_position_m) + to_vec(s.estimator.initial_position_error_m);
      init.euler_rad = math::Vec3(0.0, 0.0, v.initial_yaw_rad);
      ekf_.emplace(config_, init);
    }
    ekf_->predict(imu);
    if (fix_ && fix_->tick() != filter.last_fix_tick) {
      filter.last_fix_tick = fix_->tick();
      PositionMeasurement f;
      f.time_s = fix_->measurement_time_s();
      f.position_m = to_vec(fix_->position_m());
      f.sigma_m = to_vec(fix_->sigma_m());
      ekf_->update_position(f);
    }
    if (altimeter_ && *altimeter_ && (*altimeter_)->tick() != filter.last_altimeter_tick) {
      const msg::AltimeterSample& a = **altimeter_;
      filter.last_altimeter_tick = a.tick();
      AltitudeMeasurement h;
      h.time_s = a.measurement_time_s();
      h.height_m = a.height_m();
      h.sigma_m = a.sigma_m();
      ekf_->update_altitude(h);
    }
    const Estimate e = ekf_->estimate();
    const Counters& c = ekf_->counters();
    msg::VehicleEstimate out;
    out.vehicle_id(vehicle_id());
    out.tick(m.tick());
    out.time_s(m.time_s());
    out.position_m(to_array(e.position_m));
    out.velocity_mps(to_array(e.velocity_mps));
    out.euler_rad(to_array(e.euler_rad));
    out.body_rates_radps(to_array(e.body_rates_radps));
    const math::Vec3 euler_rates = math::euler_rates_matrix(e.euler_rad) * e.body_rates_radps;
    out.euler_rates_radps(to_array(euler_rates));
    out.accel_bias_mps2(to_array(e.accel_bias_mps2));
    out.gyro_bias_radps(to_array(e.gyro_bias_radps));
    for (int i = 0; i < 9; ++i) {
      for (int j = 0; j < 9; ++j) out.covariance()[9 * i + j] = e.covariance(i, j);
    }
    out.fixes_accepted(static_cast<std::uint32_t>(c.fixes_accepted));
    out.fixes_rejected(static_cast<std::uint32_t>(c.fixes_gated + c.fixes_out_of_window));
    out.fix_nis(e.last_fix_nis);
    estimate_.write(out);
  }

  service::Input<msg::ImuSample>& imu_ = input<msg::ImuSample>(
      service::Tick::kCurrent, service::Need::kRequired, "each step: predicts");
  service::Input<msg::PositionFix>& fix_ =
      input<msg::PositionFix>(service::Tick::kCurrent, service::Need::kRequired,
                              "at sensors.position_rate_hz: fused at its measurement time");
  service::Input<msg::AltimeterSample>* altimeter_ = input_if<msg::AltimeterSample>(
      scenario().sensors.altimeter_rate_hz > 0.0, service::Tick::kCurrent, service::Need::kRequired,
      "at sensors.altimeter_rate_hz (when it has one)");
  service::Output<msg::VehicleEstimate>& estimate_ =
      answer<msg::VehicleEstimate>("each step: its answer");
  EkfConfig config_;
  // One filter per vehicle, started on its first IMU sample.
  struct Filter {
    std::optional<Ekf> ekf;
    std::int64_t last_fix_tick = -1, last_altimeter_tick = -1;
  };
  std::vector<Filter> filters_ = std::vector<Filter>(vehicle_count());
};

class TruthService final : public service::Service {
 public:
  explicit TruthService(const ServiceOptions& o)
      : Service("estimator", o, service::Kind::kTicking) {}

 private:
  void step(const service::TickInfo&) override {
    const msg::VehicleState& v = *state_;
    msg::VehicleEstimate out;
    out.vehicle_id(vehicle_id());
    out.tick(v.tick());
    out.time_s(v.time_s());
    out.position_m(v.position_m());
    out.velocity_mps(v.velocity_mps());
    out.euler_rad(v.euler_rad());
    out.body_rates_radps(v.body_rates_radps());
    out.euler_rates_radps(v.euler_rates_radps());
    estimate_.write(out);
  }
  service::Input<msg::VehicleState>& state_ =
      input<msg::VehicleState>(service::Tick::kCurrent, service::Need::kRequired, "the truth");
  service::Output<msg::VehicleEstimate>& estimate_ =
      answer<msg::VehicleEstimate>("each step: its answer");
};

}  // namespace
}  // namespace uav::estimator

namespace uav::estimator {
service::Factory factory() {
  return service::factory_of<EstimatorService>("uav_estimator", kAbout);
}
service::Factory truth_factory() {
  return service::factory_of<TruthService>("uav_estimator_truth", kTruthAbout);
}
}  // namespace uav::estimator
