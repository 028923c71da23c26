// An error-state extended Kalman filter (report 6.2: "a state estimator, such as an EKF, to
// handle measurement uncertainty and sensor delays") fusing a delta-velocity / delta-angle IMU,
// a delayed position fix and an altimeter into position, velocity, attitude and the two IMU
// biases. Eigen only; no clock, no globals: the same calls give the same estimate bit for bit.
//
// Nominal state: position p and velocity v (world frame, z up), attitude q (body FLU to world),
// accelerometer bias b_a and gyro bias b_g (body frame). Error state (15): dp, dv, dtheta (a small
// rotation in the world frame: R_true = exp([dtheta]x) R), db_a, db_g; covariance P over it in
// that order.
//
// Prediction, per IMU sample (accel f and gyro w: the mean specific force and body rate over the
// sample's interval dt, as uav_sensors produces them, docs/ARCHITECTURE.md):
//   w' = w - b_g,  R_k = R_{k-1} exp([w' dt]x),  R_mid = R_{k-1} exp([w' dt / 2]x)
//   a  = R_mid (f - b_a) + g,   g = (0, 0, -kGravity)
//   p += v dt + a dt^2 / 2,     v += a dt
// with process noise from the sensors' declared densities (white noise: sigma^2 dt per step on
// velocity and attitude, mapped through the step's Jacobian as a bias error would be, which adds
// the small position terms; random walk: sigma^2 dt on the biases). dt = 0 (the first sample)
// only sets the body rate.
//
// Updates: a position fix (H = [I 0 0 0 0], R = diag(sigma^2)) and an altimeter sample (the
// height of the centre of mass above z = 0, H = e_z on dp). Each is gated on its normalised
// innovation squared y' S^-1 y against a chi-square bound (rejected beyond, counted) and applied
// in Joseph form; the error is then injected into the nominal state and reset to zero.
//
// Delayed measurements: a measurement taken at time t_m before the newest IMU sample is fused
// where it belongs. The filter keeps its state, covariance and IMU sample after every prediction
// for config.history_s; it rewinds to the newest kept state at or before t_m (within 1e-9 s),
// applies the update there and replays the IMU samples since, re-applying (ungated: each passed
// its gate once) the measurements fused at them, so a delayed fix never undoes the altimeter
// samples that came before it. A measurement older than the history, or newer than the newest
// IMU sample, is rejected as out of window (counted).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <deque>
#include <variant>
#include <vector>

#include "uav/math.hpp"
#include "uav/scenario.hpp"

namespace uav::estimator {

using Vec3 = math::Vec3;
using Mat15 = Eigen::Matrix<double, 15, 15>;

struct EkfConfig {
  // Process noise, the IMU's declared figures (SensorsConfig).
  double gyro_noise_density = 3.39e-4;  // [rad/s/sqrt(Hz)]
  double gyro_random_walk = 3.88e-5;    // [rad/s^2/sqrt(Hz)]
  double accel_noise_density = 4.0e-3;  // [m/s^2/sqrt(Hz)]
  double accel_random_walk = 6.0e-3;    // [m/s^3/sqrt(Hz)]
  // Initial uncertainty, 1 sigma per axis.
  double initial_position_sigma_m = 0.5;
  double initial_velocity_sigma_mps = 0.2;
  double initial_attitude_sigma_rad = 0.05;
  double initial_gyro_bias_sigma = 1.0e-3;  // [rad/s]
  double initial_accel_bias_sigma = 0.05;   // [m/s^2]
  double position_gate = 16.27;             // chi-square, 3 dof
  double altimeter_gate = 10.83;            // chi-square, 1 dof
  double history_s = 0.5;                   // [s]

  // The scenario's figures: the noises of its sensors section, the rest of its estimator section.
  static EkfConfig from(const SensorsConfig& sensors, const EstimatorConfig& estimator);
};

struct ImuMeasurement {
  double time_s = 0.0;             // [s] end of the interval
  double dt_s = 0.0;               // [s] its length (0: the first sample, no motion to integrate)
  Vec3 accel_mps2 = Vec3::Zero();  // mean specific force over the interval, body frame
  Vec3 gyro_radps = Vec3::Zero();  // mean body rate over the interval
};

struct PositionMeasurement {
  double time_s = 0.0;  // [s] when it was measured
  Vec3 position_m = Vec3::Zero();
  Vec3 sigma_m = Vec3::Constant(0.05);  // per world axis, 1 sigma
};

struct AltitudeMeasurement {
  double time_s = 0.0;  // [s] when it was measured
  double height_m = 0.0;
  double sigma_m = 0.02;
};

struct InitialState {
  double time_s = 0.0;
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_mps = Vec3::Zero();
  Vec3 euler_rad = Vec3::Zero();  // ZYX roll, pitch, yaw
};

// What an update did.
enum class UpdateResult { kAccepted, kGated, kOutOfWindow };

struct Counters {
  std::uint64_t predictions = 0;
  std::uint64_t fixes_accepted = 0, fixes_gated = 0, fixes_out_of_window = 0;
  std::uint64_t altimeter_accepted = 0, altimeter_gated = 0, altimeter_out_of_window = 0;
};

struct Estimate {
  double time_s = 0.0;  // of the newest IMU sample
  Vec3 position_m = Vec3::Zero();
  Vec3 velocity_mps = Vec3::Zero();
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();  // body to world
  Vec3 euler_rad = Vec3::Zero();                                 // ZYX roll, pitch, yaw of attitude
  Vec3 body_rates_radps = Vec3::Zero();  // the newest gyro sample less the bias estimate
  Vec3 accel_bias_mps2 = Vec3::Zero();
  Vec3 gyro_bias_radps = Vec3::Zero();
  Mat15 covariance = Mat15::Zero();  // error state dp, dv, dtheta, db_a, db_g
  double last_fix_nis = 0.0;  // normalised innovation squared of the newest fix (fused or not)
};

class Ekf {
 public:
  // Throws std::invalid_argument for a negative noise, a non-positive initial position, velocity
  // or attitude sigma, a negative initial bias sigma (0: an IMU without turn-on bias), a
  // non-positive gate, a negative history, or a non-finite initial state.
  Ekf(const EkfConfig& config, const InitialState& initial);

  // Integrates one IMU sample (its time must not go back: std::invalid_argument otherwise, and
  // for a non-finite sample, which leaves the filter unchanged).
  void predict(const ImuMeasurement& imu);
  // Each throws std::invalid_argument for a non-finite measurement or a negative sigma (leaving
  // the filter unchanged).
  UpdateResult update_position(const PositionMeasurement& fix);
  UpdateResult update_altitude(const AltitudeMeasurement& altitude);

  Estimate estimate() const;
  const Counters& counters() const { return counters_; }

 private:
  struct Nominal {
    Vec3 p = Vec3::Zero(), v = Vec3::Zero();
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    Vec3 ba = Vec3::Zero(), bg = Vec3::Zero();
  };
  using Measurement = std::variant<PositionMeasurement, AltitudeMeasurement>;
  struct Kept {  // after a prediction and the measurements fused at it
    double time_s;
    Nominal x;
    Mat15 P;
    ImuMeasurement imu;
    std::vector<Measurement> fused;  // in the order applied, replayed after the IMU sample
  };
  void propagate(const ImuMeasurement& imu);  // x_, P_ forward, no bookkeeping
  // Gated Joseph-form update of the current x_, P_ with residual y, H and R; true if applied.
  template <int M>
  bool correct(const Eigen::Matrix<double, M, 1>& y, const Eigen::Matrix<double, M, 15>& H,
               const Eigen::Matrix<double, M, M>& R, double gate, double* nis);
  // One measurement on the current x_, P_; gated unless `gated` is false (a replay).
  bool fuse(const Measurement& m, bool gated, double* nis);
  // Rewinds to the kept state at the measurement's time, fuses it there and replays;
  // kOutOfWindow if there is none.
  UpdateResult at_time(const Measurement& m, double* nis);

  EkfConfig config_;
  Nominal x_;
  Mat15 P_ = Mat15::Zero();
  double time_s_ = 0.0;
  Vec3 last_gyro_ = Vec3::Zero();
  double last_fix_nis_ = 0.0;
  std::deque<Kept> history_;
  Counters counters_;
};

}  // namespace uav::estimator
