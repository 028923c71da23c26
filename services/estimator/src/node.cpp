// uav_estimator: the error-state EKF (estimator/ekf.hpp) over sensors/imu, sensors/position and
// sensors/altimeter, publishing vehicle/estimate each step. uav_estimator_truth: the same role
// played by the truth (vehicle/state passed through with a zero covariance), which reproduces a
// run without an estimator: the swap test.
#include <cmath>
#include <vector>

#include "estimator/step.hpp"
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
      : Service("estimator", o, service::Kind::kTicking) {
    const Scenario& s = scenario();
    fix_.set_period_ticks(sample_period(s.run.rate_hz, s.sensors.position_rate_hz));
    if (altimeter_) {
      altimeter_->set_period_ticks(sample_period(s.run.rate_hz, s.sensors.altimeter_rate_hz));
    }
  }

 private:
  void step(const service::TickInfo& t) override {
    StepInputs in;
    in.imu = from_msg(*imu_);
    if (fix_) in.fix = from_msg(*fix_);
    if (altimeter_ && *altimeter_) in.altimeter = from_msg(**altimeter_);
    msg::VehicleEstimate out = to_msg(steps_[t.vehicle].step(in, t), vehicle_id());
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
  std::vector<Step> steps_ =
      per_vehicle<Step>([this](std::size_t i) { return Step(scenario(), i); });
};

class TruthService final : public service::Service {
 public:
  explicit TruthService(const ServiceOptions& o)
      : Service("estimator", o, service::Kind::kTicking) {}

 private:
  void step(const service::TickInfo& t) override {
    msg::VehicleEstimate out = to_msg(truth_.step(from_msg(*state_), t), vehicle_id());
    estimate_.write(out);
  }
  service::Input<msg::VehicleState>& state_ =
      input<msg::VehicleState>(service::Tick::kCurrent, service::Need::kRequired, "the truth");
  service::Output<msg::VehicleEstimate>& estimate_ =
      answer<msg::VehicleEstimate>("each step: its answer");
  TruthStep truth_;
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
