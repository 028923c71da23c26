// The navigation sensors (report 6.2: beyond "ideal sensing"): an IMU, a position fix and an
// altimeter, modelled from the vehicle's true state at each sensors step. Seeded; no clock: the
// same config, seed and sequence of states give the same readings with any standard library
// (std::mt19937 and our own Gaussian draws, as the beams' noise).
//
// IMU, every step: the mean specific force and body rate over the step since the previous state,
// as a delta-velocity, delta-angle IMU reports them:
//   gyro  = log(R_{k-1}^T R_k) / dt + b_g + n_g          (the exact mean rate of the rotation)
//   accel = R_mid^T ((v_k - v_{k-1}) / dt - g) + b_a + n_a,  R_mid = R_{k-1} exp(log(R_{k-1}^T R_k) / 2)
// with g = (0, 0, -kGravity), white noise n of standard deviation density / sqrt(dt) (density *
// sqrt(rate)) and biases that start at a turn-on draw (bias_sigma per axis) and walk by
// random_walk * sqrt(dt) per step. The first step has no interval: dt = 0, the instantaneous body
// rate and the specific force of the state at rest, R^T (-g), each with noise and bias.
//
// Position fix, at the steps whose tick is a multiple of run.rate_hz / position_rate_hz: the true
// position of the state position_latency_s earlier (rounded to whole steps; the oldest kept state
// while the run is younger than that), plus Gaussian noise of position_sigma_m per world axis. It
// carries the time of the state it measured.
//
// Altimeter, at the steps whose tick is a multiple of run.rate_hz / altimeter_rate_hz: the height
// of the centre of mass above the ground plane z = 0, plus Gaussian noise altimeter_sigma_m.
//
// Each sensor draws from its own generator (seeded from noise_seed and the sensor), so turning
// one on or off never changes another's readings, nor the beams'.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <random>

#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::sensors {

// The readings are the samples of sensors/imu, sensors/position and sensors/altimeter.
using ImuReading = uav::ImuSample;
using PositionReading = uav::PositionFixSample;
using AltimeterReading = uav::AltimeterSample;

struct NavigationReadings {
  std::optional<ImuReading> imu;
  std::optional<PositionReading> fix;
  std::optional<AltimeterReading> altimeter;
};

// Standard normal draws from a std::mt19937 by our own Box-Muller (the standard library's
// distributions differ between implementations).
class Gaussian {
 public:
  explicit Gaussian(std::seed_seq& seed) : generator_(seed) {}
  double uniform();  // in (0, 1)
  double operator()();
  math::Vec3 vec3();

 private:
  std::mt19937 generator_;
};

class NavigationSensors {
 public:
  // run_rate_hz: run.rate_hz, which position_rate_hz and altimeter_rate_hz divide into ticks;
  // step_s: the sensors' own step (their period). Throws std::invalid_argument for a negative
  // noise figure or a non-positive rate.
  NavigationSensors(const SensorsConfig& config, double run_rate_hz, double step_s);

  // One sensors step on the true state of its tick (tick and time_s set). Throws
  // std::invalid_argument when the state is not finite or its time goes back.
  NavigationReadings step(const VehicleSample& truth);

  // The IMU's true biases now, for tests and logs.
  math::Vec3 gyro_bias() const { return gyro_bias_; }
  math::Vec3 accel_bias() const { return accel_bias_; }

 private:
  SensorsConfig config_;
  std::int64_t fix_period_ticks_ = 0, altimeter_period_ticks_ = 0;  // 0: none
  std::size_t latency_steps_ = 0;
  std::deque<VehicleSample> history_;  // the newest last, latency_steps_ + 1 at most
  std::optional<VehicleSample> previous_;
  math::Vec3 gyro_bias_ = math::Vec3::Zero(), accel_bias_ = math::Vec3::Zero();
  Gaussian imu_noise_, fix_noise_, altimeter_noise_;
};

}  // namespace uav::sensors
