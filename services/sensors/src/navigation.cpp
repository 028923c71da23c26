#include "sensors/navigation.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "uav/params.hpp"

namespace uav::sensors {

namespace {

using math::Mat3;
using math::Vec3;

// The constant that, with noise_seed, seeds each sensor's generator: distinct per sensor so their
// streams are unrelated, and never changed (a change would change every seeded run's readings).
constexpr std::uint32_t kImuStream = 1;
constexpr std::uint32_t kFixStream = 2;
constexpr std::uint32_t kAltimeterStream = 3;

// A seed_seq built in a member initialiser, for Gaussian's constructor: the temporary lives to
// the end of that full expression, long enough to seed the generator.
std::seed_seq& lvalue(std::seed_seq&& s) { return s; }

void require_non_negative(double v, const char* key) {
  if (!(v >= 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string("navigation sensors: ") + key +
                                " must be finite and >= 0, got " + format_number(v));
  }
}

// The period in ticks of a sensor at rate_hz (0: none) in a run at run_rate_hz, which must be a
// whole number of ticks and of sensors steps, or the sensor would fall between the steps.
std::int64_t period_ticks(double rate_hz, const char* key, double run_rate_hz,
                          std::int64_t step_ticks) {
  require_non_negative(rate_hz, key);
  if (rate_hz == 0.0) return 0;
  const double ratio = run_rate_hz / rate_hz;
  const auto ticks = static_cast<std::int64_t>(std::llround(ratio));
  if (!(ticks >= 1) || std::abs(ratio - static_cast<double>(ticks)) > 1e-9 ||
      ticks % step_ticks != 0) {
    throw std::invalid_argument(std::string("navigation sensors: ") + key + " = " +
                                format_number(rate_hz) + " Hz is not the run's rate " +
                                format_number(run_rate_hz) + " Hz divided by a whole multiple of " +
                                std::to_string(step_ticks) + " ticks (the sensors' step)");
  }
  return ticks;
}

bool finite(const VehicleSample& s) {
  return std::isfinite(s.time_s) && s.position_m.allFinite() && s.velocity_mps.allFinite() &&
         s.euler_rad.allFinite() && s.body_rates_radps.allFinite();
}

// log of a rotation matrix: the rotation vector (axis times angle, angle in [0, pi]). Eigen's
// AngleAxis goes through a quaternion and an atan2, accurate for small angles too.
Vec3 log_rotation(const Mat3& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

Mat3 exp_rotation(const Vec3& v) {
  const double angle = v.norm();
  if (angle == 0.0) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, v / angle).toRotationMatrix();
}

const Vec3 kGravityWorld(0.0, 0.0, -math::kGravity);

}  // namespace

double Gaussian::uniform() {
  // 32 random bits mapped to the open interval (0, 1), as the beams' noise: mt19937's output
  // sequence is fixed by the standard, this mapping by us.
  return (static_cast<double>(generator_() & 0xffffffffu) + 0.5) / 4294967296.0;
}

double Gaussian::operator()() {
  // Box-Muller; u1 > 0, so the logarithm is finite.
  const double u1 = uniform();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * math::kPi * u2);
}

math::Vec3 Gaussian::vec3() {
  // One statement per draw: x, y, z in that order (as function arguments they would be unordered).
  const double x = (*this)();
  const double y = (*this)();
  const double z = (*this)();
  return {x, y, z};
}

NavigationSensors::NavigationSensors(const SensorsConfig& config, double run_rate_hz, double step_s)
    : config_(config),
      imu_noise_(lvalue(std::seed_seq{config.noise_seed, kImuStream})),
      fix_noise_(lvalue(std::seed_seq{config.noise_seed, kFixStream})),
      altimeter_noise_(lvalue(std::seed_seq{config.noise_seed, kAltimeterStream})) {
  if (!(run_rate_hz > 0.0) || !std::isfinite(run_rate_hz)) {
    throw std::invalid_argument("navigation sensors: the run's rate must be positive, got " +
                                format_number(run_rate_hz));
  }
  if (!(step_s > 0.0) || !std::isfinite(step_s)) {
    throw std::invalid_argument("navigation sensors: the step must be positive, got " +
                                format_number(step_s) + " s");
  }
  const double step_ratio = step_s * run_rate_hz;
  const auto step_ticks = static_cast<std::int64_t>(std::llround(step_ratio));
  if (!(step_ticks >= 1) || std::abs(step_ratio - static_cast<double>(step_ticks)) > 1e-9) {
    throw std::invalid_argument("navigation sensors: the step " + format_number(step_s) +
                                " s is not a whole number of the run's ticks at " +
                                format_number(run_rate_hz) + " Hz");
  }
  require_non_negative(config.imu_gyro_noise_density, "imu_gyro_noise_density");
  require_non_negative(config.imu_gyro_random_walk, "imu_gyro_random_walk");
  require_non_negative(config.imu_gyro_bias_sigma, "imu_gyro_bias_sigma");
  require_non_negative(config.imu_accel_noise_density, "imu_accel_noise_density");
  require_non_negative(config.imu_accel_random_walk, "imu_accel_random_walk");
  require_non_negative(config.imu_accel_bias_sigma, "imu_accel_bias_sigma");
  for (const double s : config.position_sigma_m) require_non_negative(s, "position_sigma_m");
  require_non_negative(config.position_latency_s, "position_latency_s");
  require_non_negative(config.altimeter_sigma_m, "altimeter_sigma_m");
  fix_period_ticks_ =
      period_ticks(config.position_rate_hz, "position_rate_hz", run_rate_hz, step_ticks);
  altimeter_period_ticks_ =
      period_ticks(config.altimeter_rate_hz, "altimeter_rate_hz", run_rate_hz, step_ticks);
  latency_steps_ = static_cast<std::size_t>(std::llround(config.position_latency_s / step_s));
  // The copy's rate resolved to the sensors' own (0 meant run.rate_hz): the first IMU sample has
  // no interval and takes its white noise over the nominal step.
  config_.rate_hz = 1.0 / step_s;
  if (config.imu) {
    // The turn-on biases: the first draws of the IMU's stream, gyro then accelerometer.
    gyro_bias_ = config.imu_gyro_bias_sigma * imu_noise_.vec3();
    accel_bias_ = config.imu_accel_bias_sigma * imu_noise_.vec3();
  }
}

NavigationReadings NavigationSensors::step(const VehicleSample& truth) {
  if (!finite(truth)) {
    throw std::invalid_argument("navigation sensors: the state of tick " +
                                std::to_string(truth.tick) + " is not finite");
  }
  if (previous_ && !(truth.time_s > previous_->time_s)) {
    // A repeated step would be an interval of length 0 (an infinite rate), an earlier one a
    // negative interval: either is a fault upstream.
    throw std::invalid_argument("navigation sensors: the state of tick " +
                                std::to_string(truth.tick) + " at " + format_number(truth.time_s) +
                                " s does not follow tick " + std::to_string(previous_->tick) +
                                " at " + format_number(previous_->time_s) + " s");
  }
  NavigationReadings out;

  if (config_.imu) {
    const Mat3 r_now = math::rotation_from_euler(truth.euler_rad);
    ImuReading imu;
    imu.tick = truth.tick;
    imu.time_s = truth.time_s;
    Vec3 rate, specific_force;
    if (previous_) {
      // The delta angle and delta velocity of the interval, turned into its mean rate and the
      // mean specific force, resolved at the mid-interval attitude (exact for a constant body
      // rate and a constant world acceleration: the midpoint of the geodesic).
      const double dt = truth.time_s - previous_->time_s;
      const Mat3 r_before = math::rotation_from_euler(previous_->euler_rad);
      const Vec3 delta_angle = log_rotation(r_before.transpose() * r_now);
      const Mat3 r_mid = r_before * exp_rotation(0.5 * delta_angle);
      rate = delta_angle / dt;
      specific_force =
          r_mid.transpose() * ((truth.velocity_mps - previous_->velocity_mps) / dt - kGravityWorld);
      imu.dt_s = dt;
    } else {
      // No interval yet: the instantaneous rate and the specific force of the state at rest.
      rate = truth.body_rates_radps;
      specific_force = r_now.transpose() * (-kGravityWorld);
      imu.dt_s = 0.0;
    }
    // White noise of the interval (density / sqrt(dt); the nominal step at the first sample,
    // where dt is 0), then the bias walks over the interval: 12 draws a step in a fixed order.
    const double noise_dt = imu.dt_s > 0.0 ? imu.dt_s : 1.0 / config_.rate_hz;
    const Vec3 gyro_noise =
        config_.imu_gyro_noise_density / std::sqrt(noise_dt) * imu_noise_.vec3();
    const Vec3 accel_noise =
        config_.imu_accel_noise_density / std::sqrt(noise_dt) * imu_noise_.vec3();
    const double walk = std::sqrt(imu.dt_s);
    gyro_bias_ += config_.imu_gyro_random_walk * walk * imu_noise_.vec3();
    accel_bias_ += config_.imu_accel_random_walk * walk * imu_noise_.vec3();
    imu.gyro_radps = rate + gyro_bias_ + gyro_noise;
    imu.accel_mps2 = specific_force + accel_bias_ + accel_noise;
    out.imu = imu;
  }

  // The fix measures the state latency_steps_ back: keep that many older states.
  history_.push_back(truth);
  while (history_.size() > latency_steps_ + 1) history_.pop_front();
  if (fix_period_ticks_ > 0 && truth.tick % fix_period_ticks_ == 0) {
    const VehicleSample& measured = history_.front();
    PositionReading fix;
    fix.tick = truth.tick;
    fix.time_s = truth.time_s;
    fix.measurement_time_s = measured.time_s;
    fix.sigma_m =
        Vec3(config_.position_sigma_m[0], config_.position_sigma_m[1], config_.position_sigma_m[2]);
    fix.position_m = measured.position_m + fix.sigma_m.cwiseProduct(fix_noise_.vec3());
    out.fix = fix;
  }

  if (altimeter_period_ticks_ > 0 && truth.tick % altimeter_period_ticks_ == 0) {
    AltimeterReading alt;
    alt.tick = truth.tick;
    alt.time_s = truth.time_s;
    alt.measurement_time_s = truth.time_s;
    alt.sigma_m = config_.altimeter_sigma_m;
    alt.height_m = truth.position_m.z() + alt.sigma_m * altimeter_noise_();
    out.altimeter = alt;
  }

  previous_ = truth;
  return out;
}

}  // namespace uav::sensors
