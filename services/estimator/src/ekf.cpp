#include "estimator/ekf.hpp"

#include <Eigen/Cholesky>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <variant>

#include "uav/params.hpp"

namespace uav::estimator {
namespace {

using math::Mat3;
using Mat9x3 = Eigen::Matrix<double, 9, 3>;

// Indices of the error state's blocks.
constexpr int kP = 0, kV = 3, kTheta = 6, kBa = 9, kBg = 12;

// Two times within this are the same instant: the sensors stamp a fix with the time of the IMU
// step it measured, computed the same way but not necessarily bit for bit.
constexpr double kTimeTolerance = 1e-9;

const Vec3 kGravityVector(0.0, 0.0, -math::kGravity);

Mat3 skew(const Vec3& v) {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Eigen::Quaterniond quaternion_exp(const Vec3& phi) {
  const double angle = phi.norm();
  if (angle < 1e-12) {
    // First order; AngleAxis would divide by the angle. normalized() keeps it a rotation.
    return Eigen::Quaterniond(1.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z()).normalized();
  }
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, phi / angle));
}

// The right Jacobian of SO(3): exp(phi + d) = exp(phi) exp(Jr(phi) d) to first order in d. It
// carries a gyro bias error through a finite rotation of the step.
Mat3 right_jacobian(const Vec3& phi) {
  const double angle = phi.norm();
  const Mat3 k = skew(phi);
  if (angle < 1e-6) return Mat3::Identity() - 0.5 * k + k * k / 6.0;  // the series, to angle^2
  const double a2 = angle * angle;
  return Mat3::Identity() - (1.0 - std::cos(angle)) / a2 * k +
         (angle - std::sin(angle)) / (a2 * angle) * k * k;
}

std::string number(double v) { return format_number(v); }

void require(bool ok, const std::string& what, double value, const std::string& rule) {
  if (!ok) throw std::invalid_argument("Ekf: " + what + " = " + number(value) + " " + rule);
}

void require_non_negative(double value, const std::string& what) {
  require(value >= 0.0 && std::isfinite(value), what, value, "must be finite and >= 0");
}

void require_positive(double value, const std::string& what) {
  require(value > 0.0 && std::isfinite(value), what, value, "must be finite and > 0");
}

void require_finite(const Vec3& v, const std::string& what) {
  for (int i = 0; i < 3; ++i) require(std::isfinite(v[i]), what, v[i], "must be finite");
}

// Counts an update's result in the counter of its kind, and passes it on.
UpdateResult counted(UpdateResult result, std::uint64_t& accepted, std::uint64_t& gated,
                     std::uint64_t& out_of_window) {
  switch (result) {
    case UpdateResult::kAccepted:
      ++accepted;
      break;
    case UpdateResult::kGated:
      ++gated;
      break;
    case UpdateResult::kOutOfWindow:
      ++out_of_window;
      break;
  }
  return result;
}

void validate(const EkfConfig& c) {
  require_non_negative(c.gyro_noise_density, "gyro_noise_density");
  require_non_negative(c.gyro_random_walk, "gyro_random_walk");
  require_non_negative(c.accel_noise_density, "accel_noise_density");
  require_non_negative(c.accel_random_walk, "accel_random_walk");
  require_positive(c.initial_position_sigma_m, "initial_position_sigma_m");
  require_positive(c.initial_velocity_sigma_mps, "initial_velocity_sigma_mps");
  require_positive(c.initial_attitude_sigma_rad, "initial_attitude_sigma_rad");
  // An IMU without a turn-on bias is a valid scenario (imu_*_bias_sigma: 0): a bias known to be
  // zero, which its random walk alone then lets grow.
  require_non_negative(c.initial_gyro_bias_sigma, "initial_gyro_bias_sigma");
  require_non_negative(c.initial_accel_bias_sigma, "initial_accel_bias_sigma");
  require_positive(c.position_gate, "position_gate");
  require_positive(c.altimeter_gate, "altimeter_gate");
  require_non_negative(c.history_s, "history_s");
}

}  // namespace

EkfConfig EkfConfig::from(const SensorsConfig& sensors, const EstimatorConfig& estimator) {
  EkfConfig c;
  c.gyro_noise_density = sensors.imu_gyro_noise_density;
  c.gyro_random_walk = sensors.imu_gyro_random_walk;
  c.accel_noise_density = sensors.imu_accel_noise_density;
  c.accel_random_walk = sensors.imu_accel_random_walk;
  c.initial_gyro_bias_sigma = sensors.imu_gyro_bias_sigma;
  c.initial_accel_bias_sigma = sensors.imu_accel_bias_sigma;
  c.initial_position_sigma_m = estimator.initial_position_sigma_m;
  c.initial_velocity_sigma_mps = estimator.initial_velocity_sigma_mps;
  c.initial_attitude_sigma_rad = estimator.initial_attitude_sigma_rad;
  c.position_gate = estimator.position_gate;
  c.altimeter_gate = estimator.altimeter_gate;
  c.history_s = estimator.history_s;
  return c;
}

Ekf::Ekf(const EkfConfig& config, const InitialState& initial) : config_(config) {
  validate(config_);
  require(std::isfinite(initial.time_s), "initial time_s", initial.time_s, "must be finite");
  require_finite(initial.position_m, "initial position_m");
  require_finite(initial.velocity_mps, "initial velocity_mps");
  require_finite(initial.euler_rad, "initial euler_rad");

  x_.p = initial.position_m;
  x_.v = initial.velocity_mps;
  x_.q = Eigen::Quaterniond(math::rotation_from_euler(initial.euler_rad)).normalized();
  const auto variance = [](double sigma) { return Vec3::Constant(sigma * sigma); };
  Eigen::Matrix<double, 15, 1> diagonal;
  diagonal << variance(config_.initial_position_sigma_m),
      variance(config_.initial_velocity_sigma_mps), variance(config_.initial_attitude_sigma_rad),
      variance(config_.initial_accel_bias_sigma), variance(config_.initial_gyro_bias_sigma);
  P_ = diagonal.asDiagonal();
  time_s_ = initial.time_s;

  // The initial state is kept like any predicted one, so a fix measured at the start (before or
  // at the first IMU sample) can still be fused once it arrives.
  ImuMeasurement none;
  none.time_s = time_s_;
  history_.push_back(Kept{time_s_, x_, P_, none, {}});
}

void Ekf::predict(const ImuMeasurement& imu) {
  require(std::isfinite(imu.time_s), "IMU time_s", imu.time_s, "must be finite");
  require(imu.dt_s >= 0.0 && std::isfinite(imu.dt_s), "IMU dt_s", imu.dt_s,
          "must be finite and >= 0");
  require_finite(imu.accel_mps2, "IMU accel_mps2");
  require_finite(imu.gyro_radps, "IMU gyro_radps");
  require(imu.time_s >= time_s_, "IMU time_s", imu.time_s,
          "goes back before the newest sample at " + number(time_s_));

  propagate(imu);
  time_s_ = imu.time_s;
  last_gyro_ = imu.gyro_radps;
  ++counters_.predictions;
  history_.push_back(Kept{time_s_, x_, P_, imu, {}});
  // Keep the newest state at or before time_s_ - history_s too: any measurement within the
  // history then finds a state to rewind to, whether or not history_s is a whole number of steps.
  while (history_.size() > 1 && history_[1].time_s <= time_s_ - config_.history_s) {
    history_.pop_front();
  }
}

void Ekf::propagate(const ImuMeasurement& imu) {
  const double dt = imu.dt_s;
  if (!(dt > 0.0)) return;  // the first sample: nothing to integrate

  const Vec3 rate = imu.gyro_radps - x_.bg;
  const Vec3 force = imu.accel_mps2 - x_.ba;
  const Vec3 phi = rate * dt;
  const Mat3 r0 = x_.q.toRotationMatrix();
  const Mat3 r_mid = r0 * quaternion_exp(0.5 * phi).toRotationMatrix();
  const Eigen::Quaterniond q1 = (x_.q * quaternion_exp(phi)).normalized();
  const Vec3 u = r_mid * force;  // the specific force in the world frame
  const Vec3 a = u + kGravityVector;

  x_.p += x_.v * dt + 0.5 * a * dt * dt;
  x_.v += a * dt;
  x_.q = q1;

  // The error state's transition over the step, linearised about the nominal. With the error in
  // the world frame, R_true = exp([dtheta]x) R, a specific force u rotated by R_mid errs by
  // -[u]x dtheta; a gyro bias error db_g turns R_mid by -R_mid Jr(phi/2) db_g dt/2 and R_k by
  // -R_k Jr(phi) db_g dt (world frame); an accelerometer bias error subtracts R_mid db_a from the
  // specific force. Position sees the acceleration error over dt^2/2, velocity over dt.
  const Mat3 da_dtheta = -skew(u);
  const Mat3 da_dba = -r_mid;
  const Mat3 da_dbg = skew(u) * r_mid * right_jacobian(0.5 * phi) * (0.5 * dt);
  Mat15 f = Mat15::Identity();
  const double half_dt2 = 0.5 * dt * dt;
  f.block<3, 3>(kP, kV) = Mat3::Identity() * dt;
  f.block<3, 3>(kP, kTheta) = da_dtheta * half_dt2;
  f.block<3, 3>(kP, kBa) = da_dba * half_dt2;
  f.block<3, 3>(kP, kBg) = da_dbg * half_dt2;
  f.block<3, 3>(kV, kTheta) = da_dtheta * dt;
  f.block<3, 3>(kV, kBa) = da_dba * dt;
  f.block<3, 3>(kV, kBg) = da_dbg * dt;
  f.block<3, 3>(kTheta, kBg) = -q1.toRotationMatrix() * right_jacobian(phi) * dt;

  // Process noise, discretised exactly for a sampled IMU: each sample's white noise (standard
  // deviation density / sqrt(dt)) enters the step as a bias error of that size would, through
  // the same columns of F, so Q = G (density^2 / dt) G^T with G those columns: sigma^2 dt on
  // velocity and attitude, with the position terms (sigma^2 dt^3 / 4) and the position-velocity
  // correlation (sigma^2 dt^2 / 2) a per-block figure would miss. The biases walk by
  // random_walk^2 dt per step.
  const Mat9x3 g_accel = f.block<9, 3>(0, kBa);
  const Mat9x3 g_gyro = f.block<9, 3>(0, kBg);
  const double accel_var = config_.accel_noise_density * config_.accel_noise_density / dt;
  const double gyro_var = config_.gyro_noise_density * config_.gyro_noise_density / dt;
  Mat15 q = Mat15::Zero();
  q.topLeftCorner<9, 9>() =
      accel_var * g_accel * g_accel.transpose() + gyro_var * g_gyro * g_gyro.transpose();
  q.block<3, 3>(kBa, kBa).diagonal().setConstant(config_.accel_random_walk *
                                                 config_.accel_random_walk * dt);
  q.block<3, 3>(kBg, kBg).diagonal().setConstant(config_.gyro_random_walk *
                                                 config_.gyro_random_walk * dt);

  // F P F^T + Q with the bias rows of F the identity: only the top 9 rows (and columns) change.
  Mat15 fp = P_;
  fp.topRows<9>() = f.topRows<9>() * P_;
  P_.leftCols<9>() = fp * f.topRows<9>().transpose();
  P_.rightCols<6>() = fp.rightCols<6>();
  P_ += q;
  P_ = 0.5 * (P_ + P_.transpose()).eval();
}

template <int M>
bool Ekf::correct(const Eigen::Matrix<double, M, 1>& y, const Eigen::Matrix<double, M, 15>& H,
                  const Eigen::Matrix<double, M, M>& R, double gate, double* nis) {
  const Eigen::Matrix<double, 15, M> pht = P_ * H.transpose();
  const Eigen::Matrix<double, M, M> s = H * pht + R;
  const Eigen::LLT<Eigen::Matrix<double, M, M>> llt(s);
  if (llt.info() != Eigen::Success) {
    // Only with a zero measurement noise on a state known exactly: nothing to learn from it.
    *nis = std::numeric_limits<double>::infinity();
    return false;
  }
  *nis = y.dot(llt.solve(y));
  if (!(*nis <= gate)) return false;

  // K = P H^T S^-1, through S's factor (S is symmetric).
  const Eigen::Matrix<double, 15, M> k = llt.solve(pht.transpose()).transpose();
  const Eigen::Matrix<double, 15, 1> dx = k * y;
  // Joseph form, (I - K H) P (I - K H)^T + K R K^T: stays symmetric positive semi-definite under
  // rounding and for any gain. Factored as A = P - K (H P), then A - (A H^T) K^T, which is the
  // same product without the 15 x 15 matrices I - K H.
  const Mat15 a = P_ - k * (H * P_);
  P_ = a - (a * H.transpose()) * k.transpose() + k * R * k.transpose();

  // Inject the error into the nominal state. The attitude error is a world-frame rotation, so it
  // multiplies from the left.
  const Vec3 dtheta = dx.segment<3>(kTheta);
  x_.p += dx.segment<3>(kP);
  x_.v += dx.segment<3>(kV);
  x_.q = (quaternion_exp(dtheta) * x_.q).normalized();
  x_.ba += dx.segment<3>(kBa);
  x_.bg += dx.segment<3>(kBg);

  // Reset: the error is now about the corrected nominal. For a world-frame attitude error,
  // exp(dtheta+) = exp(dtheta) exp(-dtheta_hat), whose Jacobian is I + [dtheta_hat / 2]x.
  Mat15 reset = Mat15::Identity();
  reset.block<3, 3>(kTheta, kTheta) += 0.5 * skew(dtheta);
  P_ = reset * P_ * reset.transpose();
  P_ = 0.5 * (P_ + P_.transpose()).eval();
  return true;
}

bool Ekf::fuse(const Measurement& m, bool gated, double* nis) {
  constexpr double kUngated = std::numeric_limits<double>::infinity();
  if (const auto* fix = std::get_if<PositionMeasurement>(&m)) {
    Eigen::Matrix<double, 3, 15> h = Eigen::Matrix<double, 3, 15>::Zero();
    h.block<3, 3>(0, kP).setIdentity();
    const Vec3 y = fix->position_m - x_.p;
    const Mat3 r = fix->sigma_m.cwiseProduct(fix->sigma_m).asDiagonal();
    return correct<3>(y, h, r, gated ? config_.position_gate : kUngated, nis);
  }
  const auto& altitude = std::get<AltitudeMeasurement>(m);
  Eigen::Matrix<double, 1, 15> h = Eigen::Matrix<double, 1, 15>::Zero();
  h(0, kP + 2) = 1.0;
  const Eigen::Matrix<double, 1, 1> y(altitude.height_m - x_.p.z());
  const Eigen::Matrix<double, 1, 1> r(altitude.sigma_m * altitude.sigma_m);
  return correct<1>(y, h, r, gated ? config_.altimeter_gate : kUngated, nis);
}

UpdateResult Ekf::at_time(const Measurement& m, double* nis) {
  const double t_m = std::visit([](const auto& v) { return v.time_s; }, m);
  // Newer than the newest sample: no state to fuse it into yet. Older than the history: the
  // samples to replay from there are gone.
  if (t_m > time_s_ + kTimeTolerance) return UpdateResult::kOutOfWindow;
  if (t_m < time_s_ - config_.history_s - kTimeTolerance) return UpdateResult::kOutOfWindow;
  std::size_t i = history_.size();
  while (i > 0 && history_[i - 1].time_s > t_m + kTimeTolerance) --i;
  if (i == 0) return UpdateResult::kOutOfWindow;  // before the initial state
  --i;

  const bool newest = i + 1 == history_.size();
  if (!newest) {
    x_ = history_[i].x;
    P_ = history_[i].P;
  }
  if (!fuse(m, true, nis)) {
    // Gated: correct changed nothing, so only a rewind needs undoing.
    if (!newest) {
      x_ = history_.back().x;
      P_ = history_.back().P;
    }
    return UpdateResult::kGated;
  }
  Kept& at = history_[i];
  at.x = x_;
  at.P = P_;
  at.fused.push_back(m);
  // Replay the IMU samples since, and the measurements fused at them, rewriting the kept states
  // so that a later, still older measurement rewinds onto this one's correction.
  for (std::size_t j = i + 1; j < history_.size(); ++j) {
    Kept& kept = history_[j];
    propagate(kept.imu);
    double unused = 0.0;
    for (const Measurement& earlier : kept.fused) fuse(earlier, false, &unused);
    kept.x = x_;
    kept.P = P_;
  }
  return UpdateResult::kAccepted;
}

UpdateResult Ekf::update_position(const PositionMeasurement& fix) {
  require(std::isfinite(fix.time_s), "fix time_s", fix.time_s, "must be finite");
  require_finite(fix.position_m, "fix position_m");
  for (int i = 0; i < 3; ++i) require_non_negative(fix.sigma_m[i], "fix sigma_m");

  return counted(at_time(fix, &last_fix_nis_), counters_.fixes_accepted, counters_.fixes_gated,
                 counters_.fixes_out_of_window);
}

UpdateResult Ekf::update_altitude(const AltitudeMeasurement& altitude) {
  require(std::isfinite(altitude.time_s), "altimeter time_s", altitude.time_s, "must be finite");
  require(std::isfinite(altitude.height_m), "altimeter height_m", altitude.height_m,
          "must be finite");
  require_non_negative(altitude.sigma_m, "altimeter sigma_m");

  double nis = 0.0;
  return counted(at_time(altitude, &nis), counters_.altimeter_accepted, counters_.altimeter_gated,
                 counters_.altimeter_out_of_window);
}

Estimate Ekf::estimate() const {
  Estimate e;
  e.time_s = time_s_;
  e.position_m = x_.p;
  e.velocity_mps = x_.v;
  e.attitude = x_.q;
  e.euler_rad = math::euler_from_rotation(x_.q.toRotationMatrix());
  e.body_rates_radps = last_gyro_ - x_.bg;
  e.accel_bias_mps2 = x_.ba;
  e.gyro_bias_radps = x_.bg;
  e.covariance = P_;
  e.last_fix_nis = last_fix_nis_;
  return e;
}

}  // namespace uav::estimator
