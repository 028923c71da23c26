// The error-state EKF against a truth of our own: a smooth analytic 6-DOF trajectory sampled at
// 200 Hz, with the IMU, the delayed position fix and the altimeter produced from it exactly as
// uav_sensors produces them (sensors/navigation.hpp), with seeded noise from std::mt19937 and our
// own Box-Muller, so every figure here is the same with any standard library.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "estimator/ekf.hpp"

namespace uav::estimator {
namespace {

using math::Mat3;
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

constexpr double kRateHz = 200.0;
constexpr double kDt = 1.0 / kRateHz;
constexpr int kFixPeriodSteps = 10;       // 20 Hz
constexpr int kFixLatencySteps = 10;      // 0.05 s
constexpr int kAltimeterPeriodSteps = 4;  // 50 Hz
const Vec3 kFixSigma(0.03, 0.03, 0.05);
constexpr double kAltimeterSigma = 0.02;
const Vec3 kGravityVector(0.0, 0.0, -math::kGravity);

class Normal {
 public:
  explicit Normal(std::uint32_t seed) : generator_(seed) {}
  double operator()() {
    // Uniforms in (0, 1): never 0, whose log is infinite.
    const double u1 = (static_cast<double>(generator_()) + 0.5) / 4294967296.0;
    const double u2 = (static_cast<double>(generator_()) + 0.5) / 4294967296.0;
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * math::kPi * u2);
  }
  Vec3 vec3() {
    const double x = (*this)();
    const double y = (*this)();
    return {x, y, (*this)()};
  }

 private:
  std::mt19937 generator_;
};

Mat3 so3_exp(const Vec3& phi) {
  const double angle = phi.norm();
  if (angle < 1e-15) return Mat3::Identity();
  return Eigen::AngleAxisd(angle, phi / angle).toRotationMatrix();
}

Vec3 so3_log(const Mat3& r) {
  const Eigen::AngleAxisd aa(r);
  return aa.angle() * aa.axis();
}

struct Truth {
  Vec3 p, v, euler, body_rate;
  Mat3 R;
};

// A Lissajous figure in x and y (always accelerating horizontally, which makes yaw observable),
// a slow climb and descent, yaw turning steadily and roll and pitch rocking independently of the
// acceleration (any smooth attitude will do: the IMU is generated from it, not from a thrust
// model).
Truth truth_at(double t) {
  Truth s;
  s.p = {2.5 * std::sin(0.7 * t), 2.0 * std::sin(0.9 * t + 0.5), 2.0 + 0.5 * std::sin(0.5 * t)};
  s.v = {2.5 * 0.7 * std::cos(0.7 * t), 2.0 * 0.9 * std::cos(0.9 * t + 0.5),
         0.5 * 0.5 * std::cos(0.5 * t)};
  s.euler = {0.15 * std::sin(1.1 * t), 0.1 * std::sin(0.7 * t + 1.0),
             0.25 * t + 0.5 * std::sin(0.4 * t)};
  const Vec3 euler_rates(0.15 * 1.1 * std::cos(1.1 * t), 0.1 * 0.7 * std::cos(0.7 * t + 1.0),
                         0.25 + 0.5 * 0.4 * std::cos(0.4 * t));
  s.body_rate = math::euler_rates_matrix_inverse(s.euler) * euler_rates;
  s.R = math::rotation_from_euler(s.euler);
  return s;
}

struct Step {
  Truth truth;
  Vec3 accel_bias, gyro_bias;  // the IMU's true biases in this sample
  ImuMeasurement imu;
  std::optional<PositionMeasurement> fix;  // delivered at this step, measured earlier
  std::optional<AltitudeMeasurement> altitude;
};

// The sensors' models, from consecutive true states (sensors/navigation.hpp).
std::vector<Step> simulate(std::uint32_t seed, double duration_s) {
  const EkfConfig c;  // the IMU's figures are the sensors' defaults
  Normal imu_noise(seed * 7919u + 1u), fix_noise(seed * 7919u + 2u),
      altimeter_noise(seed * 7919u + 3u);
  Vec3 ba = c.initial_accel_bias_sigma * imu_noise.vec3();
  Vec3 bg = c.initial_gyro_bias_sigma * imu_noise.vec3();
  const int n = static_cast<int>(std::lround(duration_s * kRateHz)) + 1;
  std::vector<Step> steps(n);
  for (int k = 0; k < n; ++k) {
    Step& s = steps[k];
    const double t = k * kDt;
    s.truth = truth_at(t);
    ImuMeasurement& imu = s.imu;
    imu.time_s = t;
    if (k == 0) {
      // No interval yet: the instantaneous rate and the specific force of the state at rest.
      const double rate_sigma = std::sqrt(kRateHz);
      imu.dt_s = 0.0;
      imu.gyro_radps =
          s.truth.body_rate + bg + c.gyro_noise_density * rate_sigma * imu_noise.vec3();
      imu.accel_mps2 = s.truth.R.transpose() * (-kGravityVector) + ba +
                       c.accel_noise_density * rate_sigma * imu_noise.vec3();
    } else {
      ba += c.accel_random_walk * std::sqrt(kDt) * imu_noise.vec3();
      bg += c.gyro_random_walk * std::sqrt(kDt) * imu_noise.vec3();
      const Truth& prev = steps[k - 1].truth;
      const Vec3 phi = so3_log(prev.R.transpose() * s.truth.R);
      const Mat3 r_mid = prev.R * so3_exp(0.5 * phi);
      imu.dt_s = kDt;
      imu.gyro_radps = phi / kDt + bg + c.gyro_noise_density / std::sqrt(kDt) * imu_noise.vec3();
      imu.accel_mps2 = r_mid.transpose() * ((s.truth.v - prev.v) / kDt - kGravityVector) + ba +
                       c.accel_noise_density / std::sqrt(kDt) * imu_noise.vec3();
    }
    s.accel_bias = ba;
    s.gyro_bias = bg;
    if (k % kFixPeriodSteps == 0 && k >= kFixLatencySteps) {
      const int measured = k - kFixLatencySteps;
      PositionMeasurement fix;
      fix.time_s = measured * kDt;
      fix.position_m = steps[measured].truth.p + kFixSigma.cwiseProduct(fix_noise.vec3());
      fix.sigma_m = kFixSigma;
      s.fix = fix;
    }
    if (k % kAltimeterPeriodSteps == 0) {
      AltitudeMeasurement altitude;
      altitude.time_s = t;
      altitude.height_m = s.truth.p.z() + kAltimeterSigma * altimeter_noise();
      altitude.sigma_m = kAltimeterSigma;
      s.altitude = altitude;
    }
  }
  return steps;
}

// The 9-dof error truth - estimate: position, velocity and the world-frame attitude error
// log(R_true R_est^T), the filter's own definition (R_true = exp([dtheta]x) R_est).
Vec9 error9(const Truth& truth, const Estimate& e) {
  Vec9 err;
  err << truth.p - e.position_m, truth.v - e.velocity_mps,
      so3_log(truth.R * e.attitude.toRotationMatrix().transpose());
  return err;
}

double nees(const Vec9& err, const Mat9& p) { return err.dot(p.ldlt().solve(err)); }

// The chi-square quantile with k degrees of freedom at a standard normal quantile z
// (Wilson-Hilferty: accurate to a fraction of a percent for k >= 3).
double chi_square_quantile(double k, double z) {
  const double a = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - a + z * std::sqrt(a), 3.0);
}
constexpr double kZ975 = 1.959963985;

// The filter's initial guess: the truth plus an error drawn from the declared initial
// covariance (the biases start at zero, the truth's at a draw of the same sigma), so the
// filter's belief is right from the first sample.
InitialState drawn_initial(const Truth& truth, const EkfConfig& c, std::uint32_t seed) {
  Normal normal(seed * 7919u + 4u);
  InitialState init;
  init.position_m = truth.p + c.initial_position_sigma_m * normal.vec3();
  init.velocity_mps = truth.v + c.initial_velocity_sigma_mps * normal.vec3();
  const Vec3 dtheta = c.initial_attitude_sigma_rad * normal.vec3();
  init.euler_rad = math::euler_from_rotation(so3_exp(-dtheta) * truth.R);
  return init;
}

InitialState exact_initial(const Truth& truth) {
  InitialState init;
  init.position_m = truth.p;
  init.velocity_mps = truth.v;
  init.euler_rad = truth.euler;
  return init;
}

// One step's calls, as the node makes them: the IMU sample, then the fix it delivered (with its
// measurement time, or stamped as current when `delayed` is false), then the altimeter.
void feed(Ekf& ekf, const Step& s, bool delayed = true) {
  ekf.predict(s.imu);
  if (s.fix) {
    PositionMeasurement fix = *s.fix;
    if (!delayed) fix.time_s = s.imu.time_s;
    ekf.update_position(fix);
  }
  if (s.altitude) ekf.update_altitude(*s.altitude);
}

struct Rms {
  double position = 0.0, velocity = 0.0, attitude = 0.0;
};

Rms rms_after(const std::vector<Step>& steps, const std::vector<Estimate>& estimates,
              double from_s) {
  Rms r;
  int n = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    if (steps[k].imu.time_s < from_s) continue;
    const Vec9 err = error9(steps[k].truth, estimates[k]);
    r.position += err.head<3>().squaredNorm();
    r.velocity += err.segment<3>(3).squaredNorm();
    r.attitude += err.tail<3>().squaredNorm();
    ++n;
  }
  r.position = std::sqrt(r.position / n);
  r.velocity = std::sqrt(r.velocity / n);
  r.attitude = std::sqrt(r.attitude / n);
  return r;
}

std::vector<Estimate> run(Ekf& ekf, const std::vector<Step>& steps, bool delayed = true) {
  std::vector<Estimate> estimates;
  estimates.reserve(steps.size());
  for (const Step& s : steps) {
    feed(ekf, s, delayed);
    estimates.push_back(ekf.estimate());
  }
  return estimates;
}

// Consistency over Monte Carlo runs: M = 20 independent runs of 60 s (truth noise, biases and
// initial error all drawn), the 9-dof NEES (and each 3-dof block's) sampled every 0.1 s after 2 s.
//
// 1. The run-average of the 9-dof NEES at a given time is chi-square(9M) / M for a consistent
//    filter, inside [chi2(0.025, 9M), chi2(0.975, 9M)] / M 95 % of the time; we require 90 % of
//    the sampled times. The times are correlated (a yaw or bias error persists for seconds), so
//    the fraction scatters: over 10 disjoint sets of 20 seeds of this setup the filter scored
//    87-99 % (mean 94.6 %), while with its noise figures 0.8 or 1.25 times the truth's it scored
//    under 85 %, and 0.6 or 1.6 times under 30 %.
// 2. Pooled over runs and times, each single NEES (9-dof and each block, so an over-confident
//    block cannot hide behind an under-confident one) is inside its own two-sided 95 % interval
//    for at least 92 % of the samples (93-96 % in those 10 sets; 75-85 % with the noise figures
//    0.6 times the truth's).
// 3. The pooled mean of the 9-dof NEES is within 12 % of 9 (0.94-1.09 times 9 in those sets,
//    0.80-0.87 and 1.15-1.21 times 9 with the noise figures 1.25 and 0.8 times the truth's).
TEST(EkfConsistency, MonteCarloNeesWithinChiSquareBounds) {
  constexpr int kRuns = 20;
  constexpr double kDuration = 60.0;
  constexpr int kSampleSteps = 20;  // 0.1 s
  const EkfConfig config;
  const auto start = std::chrono::steady_clock::now();
  // Per block (9-dof, position, velocity, attitude): the sum over runs at each sampled time, and
  // the pooled count of single NEES inside their interval.
  constexpr int kBlocks = 4;
  const double dof[kBlocks] = {9.0, 3.0, 3.0, 3.0};
  const char* name[kBlocks] = {"9-dof", "position", "velocity", "attitude"};
  std::vector<double> sums[kBlocks];
  int pooled_inside[kBlocks] = {0, 0, 0, 0};
  int pooled_count = 0;
  for (int run_index = 0; run_index < kRuns; ++run_index) {
    const std::uint32_t seed = 100u + static_cast<std::uint32_t>(run_index);
    const std::vector<Step> steps = simulate(seed, kDuration);
    Ekf ekf(config, drawn_initial(steps[0].truth, config, seed));
    std::size_t sample = 0;
    for (std::size_t k = 0; k < steps.size(); ++k) {
      feed(ekf, steps[k]);
      if (steps[k].imu.time_s < 2.0 - 1e-9 || k % kSampleSteps != 0) continue;
      const Estimate e = ekf.estimate();
      const Vec9 err = error9(steps[k].truth, e);
      const Mat9 p = e.covariance.topLeftCorner<9, 9>();
      double value[kBlocks];
      value[0] = nees(err, p);
      for (int b = 1; b < kBlocks; ++b) {
        const int i = 3 * (b - 1);
        const Vec3 part = err.segment<3>(i);
        value[b] = part.dot(p.block<3, 3>(i, i).ldlt().solve(part));
      }
      for (int b = 0; b < kBlocks; ++b) {
        if (sums[b].size() <= sample) sums[b].push_back(0.0);
        sums[b][sample] += value[b];
        pooled_inside[b] += value[b] >= chi_square_quantile(dof[b], -kZ975) &&
                            value[b] <= chi_square_quantile(dof[b], kZ975);
      }
      ++pooled_count;
      ++sample;
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "[ NEES     ] " << kRuns << " runs x " << kDuration << " s in " << seconds << " s\n";

  for (int b = 0; b < kBlocks; ++b) {
    const double lo = chi_square_quantile(dof[b] * kRuns, -kZ975) / kRuns;
    const double hi = chi_square_quantile(dof[b] * kRuns, kZ975) / kRuns;
    int inside = 0;
    double mean = 0.0;
    for (double s : sums[b]) {
      const double average = s / kRuns;
      inside += average >= lo && average <= hi;
      mean += average;
    }
    mean /= sums[b].size();
    const double fraction = static_cast<double>(inside) / sums[b].size();
    const double pooled = static_cast<double>(pooled_inside[b]) / pooled_count;
    std::cout << "[ NEES     ] " << name[b] << ": mean " << mean << " (dof " << dof[b] << "); "
              << kRuns << "-run average inside [" << lo << ", " << hi << "] at " << 100.0 * fraction
              << " % of " << sums[b].size() << " times; single NEES inside "
              << "their 95 % interval: " << 100.0 * pooled << " %\n";
    if (b == 0) {
      EXPECT_GE(fraction, 0.90) << name[b];
      EXPECT_GT(mean, 0.88 * dof[b]) << name[b];
      EXPECT_LT(mean, 1.12 * dof[b]) << name[b];
    }
    EXPECT_GE(pooled, 0.92) << name[b];
  }
}

// A long run, for the figures (printed) and against gross accuracy bounds: the fix alone has
// 0.03-0.05 m of noise per axis, which the IMU smooths to about half.
TEST(EkfAccuracy, LongRunRmsErrors) {
  const std::vector<Step> steps = simulate(7u, 60.0);
  const EkfConfig config;
  Ekf ekf(config, drawn_initial(steps[0].truth, config, 7u));
  const auto start = std::chrono::steady_clock::now();
  const std::vector<Estimate> estimates = run(ekf, steps);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const Rms r = rms_after(steps, estimates, 2.0);
  double nees_sum = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < steps.size(); k += 20) {
    if (steps[k].imu.time_s < 2.0) continue;
    nees_sum +=
        nees(error9(steps[k].truth, estimates[k]), estimates[k].covariance.topLeftCorner<9, 9>());
    ++n;
  }
  const Estimate& last = estimates.back();
  std::cout << "[ RMS      ] 60 s after 2 s: position " << r.position << " m, velocity "
            << r.velocity << " m/s, attitude " << r.attitude << " rad; mean NEES " << nees_sum / n
            << " (9 dof); accel bias error "
            << (steps.back().accel_bias - last.accel_bias_mps2).norm() << " m/s^2, gyro bias error "
            << (steps.back().gyro_bias - last.gyro_bias_radps).norm() << " rad/s; filter "
            << seconds << " s for " << steps.size() << " samples\n";
  EXPECT_LT(r.position, 0.03);
  EXPECT_LT(r.velocity, 0.05);
  EXPECT_LT(r.attitude, 0.01);
  const Counters& c = ekf.counters();
  std::cout << "[ RMS      ] gated: " << c.fixes_gated << " of " << c.fixes_accepted + c.fixes_gated
            << " fixes, " << c.altimeter_gated << " of " << c.altimeter_accepted + c.altimeter_gated
            << " altimeter samples\n";
  EXPECT_EQ(c.predictions, steps.size());
  EXPECT_EQ(c.fixes_out_of_window + c.altimeter_out_of_window, 0u);
  EXPECT_EQ(c.fixes_accepted + c.fixes_gated, 1200u);  // 20 Hz for 60 s, the first after 0.05 s
  // The 99.9 % gates reject 0.1 % of good samples: 1.2 fixes and 3 altimeter samples expected.
  EXPECT_LE(c.fixes_gated + c.altimeter_gated, 10u);
}

// From a wrong start: 2 m off in position (sigma 3 m) and 0.3 rad off in yaw (sigma 0.3 rad).
// The first fixes pull the position in; the yaw follows from the horizontal acceleration, which
// a wrong heading turns into a position drift the fixes see.
TEST(EkfConvergence, FromWrongPositionAndYaw) {
  const std::vector<Step> steps = simulate(3u, 20.0);
  EkfConfig config;
  config.initial_position_sigma_m = 3.0;
  config.initial_attitude_sigma_rad = 0.3;
  InitialState init = exact_initial(steps[0].truth);
  init.position_m += Vec3(1.2, -1.6, 0.0);  // 2 m
  init.euler_rad.z() += 0.3;
  Ekf ekf(config, init);
  const std::vector<Estimate> estimates = run(ekf, steps);

  // The last time each error was above its bound: it is below from then on.
  double position_settled = 0.0, attitude_coarse = 0.0, attitude_fine = 0.0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const Vec9 err = error9(steps[k].truth, estimates[k]);
    const double t = steps[k].imu.time_s;
    if (err.head<3>().norm() >= 0.1) position_settled = t;
    if (err.tail<3>().norm() >= 0.05) attitude_coarse = t;
    if (err.tail<3>().norm() >= 0.02) attitude_fine = t;
  }
  const Vec9 final_error = error9(steps.back().truth, estimates.back());
  std::cout << "[ CONVERGE ] position below 0.1 m for good after " << position_settled
            << " s; attitude below 0.05 rad after " << attitude_coarse
            << " s, below 0.02 rad after " << attitude_fine << " s; attitude error at 20 s "
            << final_error.tail<3>().norm() << " rad (yaw sigma "
            << std::sqrt(estimates.back().covariance(8, 8)) << " rad)\n";
  EXPECT_LT(position_settled, 3.0);
  EXPECT_LT(attitude_coarse, 4.0);
  EXPECT_LT(attitude_fine, 10.0);
  EXPECT_LE(ekf.counters().fixes_gated, 2u);  // the first fixes, 2 m off, are not rejected
}

// One fix 5 m off is gated and counted, and changes nothing; a normal fix right after is fused.
TEST(EkfOutlier, DisplacedFixIsGated) {
  const std::vector<Step> steps = simulate(11u, 12.0);
  const EkfConfig config;
  Ekf ekf(config, exact_initial(steps[0].truth));
  std::size_t k = 0;
  for (; steps[k].imu.time_s < 10.0 || !steps[k].fix; ++k) feed(ekf, steps[k]);
  const std::uint64_t gated = ekf.counters().fixes_gated;
  ekf.predict(steps[k].imu);
  const Estimate before = ekf.estimate();

  PositionMeasurement outlier = *steps[k].fix;
  outlier.position_m += Vec3(3.0, 4.0, 0.0);  // 5 m
  EXPECT_EQ(ekf.update_position(outlier), UpdateResult::kGated);
  EXPECT_EQ(ekf.counters().fixes_gated, gated + 1);
  const Estimate after = ekf.estimate();
  EXPECT_GT(after.last_fix_nis, config.position_gate);
  EXPECT_LT((after.position_m - before.position_m).norm(), 0.02);
  EXPECT_LT((after.velocity_mps - before.velocity_mps).norm(), 0.02);
  EXPECT_TRUE(after.covariance == before.covariance);

  const std::uint64_t accepted = ekf.counters().fixes_accepted;
  EXPECT_EQ(ekf.update_position(*steps[k].fix), UpdateResult::kAccepted);
  EXPECT_EQ(ekf.counters().fixes_accepted, accepted + 1);
  EXPECT_LT(ekf.estimate().last_fix_nis, config.position_gate);
  EXPECT_LT(error9(steps[k].truth, ekf.estimate()).head<3>().norm(), 0.1);
}

// No fixes for 3 s (the altimeter goes on): the position covariance grows, the error stays
// within 3 sigma per axis, and when the fixes return the error is below 0.1 m within 1 s.
TEST(EkfDropout, ThreeSecondsWithoutFixes) {
  const std::vector<Step> steps = simulate(5u, 16.0);
  const EkfConfig config;
  Ekf ekf(config, exact_initial(steps[0].truth));
  constexpr double kFrom = 8.0, kTo = 11.0;
  double sigma_before = 0.0, sigma_end = 0.0, max_error = 0.0, max_ratio = 0.0;
  double recovered = kTo;  // the last time after the dropout with the error >= 0.1 m
  std::optional<UpdateResult> first_back;
  for (const Step& s : steps) {
    const double t = s.imu.time_s;
    const bool dropped = t >= kFrom - 1e-9 && t < kTo - 1e-9;
    ekf.predict(s.imu);
    if (s.fix && !dropped) {
      const UpdateResult result = ekf.update_position(*s.fix);
      if (t >= kTo - 1e-9 && !first_back) first_back = result;
    }
    if (s.altitude) ekf.update_altitude(*s.altitude);
    const Estimate e = ekf.estimate();
    const Vec3 err = s.truth.p - e.position_m;
    const Vec3 sigma = e.covariance.diagonal().head<3>().cwiseSqrt();
    if (std::abs(t - (kFrom - kDt)) < 1e-9) sigma_before = sigma.head<2>().norm();
    if (dropped) {
      sigma_end = sigma.head<2>().norm();
      max_error = std::max(max_error, err.norm());
      max_ratio = std::max(max_ratio, err.cwiseQuotient(sigma).cwiseAbs().maxCoeff());
    }
    if (t >= kTo && err.norm() >= 0.1) recovered = t;
  }
  std::cout << "[ DROPOUT  ] horizontal sigma " << sigma_before << " -> " << sigma_end
            << " m; max error " << max_error << " m, max |error| / sigma " << max_ratio
            << "; below 0.1 m " << recovered - kTo << " s after the fixes return\n";
  EXPECT_GT(sigma_end, 5.0 * sigma_before);
  EXPECT_LE(max_ratio, 3.0);
  EXPECT_LT(recovered - kTo, 1.0);
  EXPECT_EQ(first_back, UpdateResult::kAccepted);  // not gated after the gap
}

// The same data, the fixes fused at their measurement time or as if measured when delivered:
// 0.05 s of latency at up to 2.5 m/s is a lag of centimetres, which only the first removes.
TEST(EkfDelayed, FusingAtMeasurementTimeBeatsTreatingAsCurrent) {
  const std::vector<Step> steps = simulate(21u, 30.0);
  const EkfConfig config;
  Ekf delayed(config, exact_initial(steps[0].truth));
  Ekf current(config, exact_initial(steps[0].truth));
  const Rms a = rms_after(steps, run(delayed, steps, true), 2.0);
  const Rms b = rms_after(steps, run(current, steps, false), 2.0);
  std::cout << "[ DELAYED  ] RMS position " << a.position << " m fused at measurement time, "
            << b.position << " m as current (" << current.counters().fixes_gated
            << " fixes gated); velocity " << a.velocity << " vs " << b.velocity << " m/s\n";
  EXPECT_LT(a.position, 0.5 * b.position);
  EXPECT_LT(a.velocity, b.velocity);
}

// A delayed fix gives bit for bit the estimate of the same fix fused when it was measured (the
// altimeter samples in between are replayed), and a fix at the start (t = 0, before any motion)
// can still be fused once delivered.
TEST(EkfDelayed, RewindAndReplayMatchesOnTimeFusion) {
  const std::vector<Step> steps = simulate(8u, 6.0);
  const EkfConfig config;
  Ekf on_time(config, exact_initial(steps[0].truth));
  Ekf late(config, exact_initial(steps[0].truth));
  std::optional<PositionMeasurement> pending;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    Step s = steps[k];
    // The ground truth's own fix: measured now, delivered kFixLatencySteps later.
    PositionMeasurement fix;
    fix.time_s = s.imu.time_s;
    fix.position_m = s.truth.p + Vec3(0.01, -0.02, 0.015);
    fix.sigma_m = kFixSigma;
    s.fix.reset();
    on_time.predict(s.imu);
    late.predict(s.imu);
    if (s.altitude) {
      on_time.update_altitude(*s.altitude);
      late.update_altitude(*s.altitude);
    }
    if (k % kFixPeriodSteps == 0) {
      EXPECT_EQ(on_time.update_position(fix), UpdateResult::kAccepted);
    }
    if (k % kFixPeriodSteps == 0 && k >= kFixLatencySteps) {
      PositionMeasurement old = fix;
      old.time_s = steps[k - kFixLatencySteps].imu.time_s;
      old.position_m = steps[k - kFixLatencySteps].truth.p + Vec3(0.01, -0.02, 0.015);
      EXPECT_EQ(late.update_position(old), UpdateResult::kAccepted) << "at " << s.imu.time_s;
    }
  }
  // The late filter has not had the fixes of the last 0.05 s yet: give them, then compare.
  for (std::size_t k = steps.size() - kFixLatencySteps; k < steps.size(); ++k) {
    if (k % kFixPeriodSteps != 0) continue;
    PositionMeasurement fix;
    fix.time_s = steps[k].imu.time_s;
    fix.position_m = steps[k].truth.p + Vec3(0.01, -0.02, 0.015);
    fix.sigma_m = kFixSigma;
    EXPECT_EQ(late.update_position(fix), UpdateResult::kAccepted);
  }
  const Estimate a = on_time.estimate(), b = late.estimate();
  EXPECT_TRUE(a.position_m == b.position_m);
  EXPECT_TRUE(a.velocity_mps == b.velocity_mps);
  EXPECT_TRUE(a.attitude.coeffs() == b.attitude.coeffs());
  EXPECT_TRUE(a.covariance == b.covariance);
  EXPECT_EQ(a.last_fix_nis, b.last_fix_nis);
  EXPECT_EQ(on_time.counters().fixes_accepted, late.counters().fixes_accepted);
  EXPECT_EQ(late.counters().altimeter_accepted, on_time.counters().altimeter_accepted);
}

// Out of window: older than history_s behind the newest sample, or newer than it; counted, and
// the estimate unchanged. A fix exactly history_s old is still inside.
TEST(EkfDelayed, OutOfWindow) {
  const std::vector<Step> steps = simulate(9u, 3.0);
  const EkfConfig config;
  Ekf ekf(config, exact_initial(steps[0].truth));
  for (const Step& s : steps) feed(ekf, s);
  const Estimate before = ekf.estimate();
  const std::uint64_t accepted = ekf.counters().fixes_accepted;

  PositionMeasurement fix;
  fix.position_m = steps.back().truth.p;
  fix.sigma_m = kFixSigma;
  fix.time_s = before.time_s - config.history_s - 0.01;
  EXPECT_EQ(ekf.update_position(fix), UpdateResult::kOutOfWindow);
  fix.time_s = before.time_s + 0.01;
  EXPECT_EQ(ekf.update_position(fix), UpdateResult::kOutOfWindow);
  AltitudeMeasurement altitude;
  altitude.height_m = steps.back().truth.p.z();
  altitude.time_s = before.time_s - config.history_s - 0.01;
  EXPECT_EQ(ekf.update_altitude(altitude), UpdateResult::kOutOfWindow);
  EXPECT_EQ(ekf.counters().fixes_out_of_window, 2u);
  EXPECT_EQ(ekf.counters().altimeter_out_of_window, 1u);
  EXPECT_EQ(ekf.counters().fixes_accepted, accepted);
  const Estimate after = ekf.estimate();
  EXPECT_TRUE(after.position_m == before.position_m);
  EXPECT_TRUE(after.covariance == before.covariance);

  const std::size_t oldest =
      steps.size() - 1 - static_cast<std::size_t>(std::lround(config.history_s / kDt));
  fix.time_s = steps[oldest].imu.time_s;
  fix.position_m = steps[oldest].truth.p;
  EXPECT_EQ(ekf.update_position(fix), UpdateResult::kAccepted);
}

// The initial state is kept: a fix measured at t = 0 is fused after the first samples.
TEST(EkfDelayed, FixMeasuredAtTheStart) {
  const std::vector<Step> steps = simulate(4u, 0.2);
  const EkfConfig config;
  Ekf ekf(config, exact_initial(steps[0].truth));
  for (int k = 0; k <= kFixLatencySteps; ++k) ekf.predict(steps[k].imu);
  const double sigma_before = std::sqrt(ekf.estimate().covariance(0, 0));
  PositionMeasurement fix;
  fix.time_s = 0.0;
  fix.position_m = steps[0].truth.p;
  fix.sigma_m = kFixSigma;
  EXPECT_EQ(ekf.update_position(fix), UpdateResult::kAccepted);
  EXPECT_LT(std::sqrt(ekf.estimate().covariance(0, 0)), 0.1 * sigma_before);
}

TEST(EkfDelayed, Deterministic) {
  const std::vector<Step> steps = simulate(13u, 5.0);
  const EkfConfig config;
  Ekf a(config, drawn_initial(steps[0].truth, config, 13u));
  Ekf b(config, drawn_initial(steps[0].truth, config, 13u));
  const std::vector<Estimate> ea = run(a, steps), eb = run(b, steps);
  for (std::size_t k = 0; k < steps.size(); ++k) {
    ASSERT_TRUE(ea[k].position_m == eb[k].position_m) << k;
    ASSERT_TRUE(ea[k].velocity_mps == eb[k].velocity_mps) << k;
    ASSERT_TRUE(ea[k].attitude.coeffs() == eb[k].attitude.coeffs()) << k;
    ASSERT_TRUE(ea[k].covariance == eb[k].covariance) << k;
    ASSERT_TRUE(ea[k].accel_bias_mps2 == eb[k].accel_bias_mps2) << k;
    ASSERT_TRUE(ea[k].gyro_bias_radps == eb[k].gyro_bias_radps) << k;
  }
}

TEST(EkfValidation, RejectsBadConfig) {
  const InitialState init;
  const auto throws = [&](auto mutate) {
    EkfConfig c;
    mutate(c);
    EXPECT_THROW(Ekf(c, init), std::invalid_argument);
  };
  throws([](EkfConfig& c) { c.gyro_noise_density = -1e-4; });
  throws([](EkfConfig& c) { c.accel_random_walk = -1.0; });
  throws([](EkfConfig& c) { c.accel_noise_density = std::nan(""); });
  throws([](EkfConfig& c) { c.initial_position_sigma_m = 0.0; });
  throws([](EkfConfig& c) { c.initial_velocity_sigma_mps = -0.1; });
  throws([](EkfConfig& c) { c.initial_attitude_sigma_rad = 0.0; });
  throws([](EkfConfig& c) { c.initial_gyro_bias_sigma = -1e-3; });
  throws([](EkfConfig& c) { c.position_gate = 0.0; });
  throws([](EkfConfig& c) { c.altimeter_gate = -1.0; });
  throws([](EkfConfig& c) { c.history_s = -0.1; });
  try {
    EkfConfig c;
    c.history_s = -0.25;
    Ekf ekf(c, init);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("history_s = -0.25"), std::string::npos) << e.what();
  }
  // An IMU without turn-on bias, zero noise figures: valid.
  EkfConfig ideal;
  ideal.initial_gyro_bias_sigma = ideal.initial_accel_bias_sigma = 0.0;
  ideal.gyro_noise_density = ideal.accel_random_walk = 0.0;
  EXPECT_NO_THROW(Ekf(ideal, init));

  InitialState bad;
  bad.euler_rad.y() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(Ekf(EkfConfig{}, bad), std::invalid_argument);
  bad = InitialState{};
  bad.position_m.x() = std::nan("");
  EXPECT_THROW(Ekf(EkfConfig{}, bad), std::invalid_argument);
}

TEST(EkfValidation, RejectsBadSamplesAndLeavesTheFilterUnchanged) {
  Ekf ekf(EkfConfig{}, InitialState{});
  ImuMeasurement imu;
  imu.time_s = 0.0;
  imu.accel_mps2 = Vec3(0.0, 0.0, math::kGravity);
  ekf.predict(imu);
  imu.time_s = 0.005;
  imu.dt_s = 0.005;
  ekf.predict(imu);
  const Estimate before = ekf.estimate();

  ImuMeasurement bad = imu;
  bad.time_s = 0.01;
  bad.gyro_radps.y() = std::nan("");
  EXPECT_THROW(ekf.predict(bad), std::invalid_argument);
  bad = imu;
  bad.time_s = 0.01;
  bad.accel_mps2.z() = std::numeric_limits<double>::infinity();
  EXPECT_THROW(ekf.predict(bad), std::invalid_argument);
  bad = imu;
  bad.time_s = 0.01;
  bad.dt_s = -0.005;
  EXPECT_THROW(ekf.predict(bad), std::invalid_argument);
  bad = imu;
  bad.time_s = 0.004;  // back in time
  EXPECT_THROW(ekf.predict(bad), std::invalid_argument);

  PositionMeasurement fix;
  fix.time_s = 0.005;
  fix.position_m.x() = std::nan("");
  EXPECT_THROW(ekf.update_position(fix), std::invalid_argument);
  fix.position_m = Vec3::Zero();
  fix.sigma_m.z() = -0.05;
  EXPECT_THROW(ekf.update_position(fix), std::invalid_argument);
  AltitudeMeasurement altitude;
  altitude.time_s = 0.005;
  altitude.height_m = std::nan("");
  EXPECT_THROW(ekf.update_altitude(altitude), std::invalid_argument);

  const Estimate after = ekf.estimate();
  EXPECT_EQ(after.time_s, before.time_s);
  EXPECT_TRUE(after.position_m == before.position_m);
  EXPECT_TRUE(after.covariance == before.covariance);
  EXPECT_EQ(ekf.counters().predictions, 2u);
  EXPECT_EQ(ekf.counters().fixes_accepted + ekf.counters().fixes_gated, 0u);

  // The same time again is not going back (a sample may repeat its time with dt = 0).
  imu.dt_s = 0.0;
  EXPECT_NO_THROW(ekf.predict(imu));
}

TEST(EkfConfig, FromScenarioSections) {
  SensorsConfig sensors;
  sensors.imu_gyro_noise_density = 1e-3;
  sensors.imu_gyro_random_walk = 2e-4;
  sensors.imu_gyro_bias_sigma = 3e-3;
  sensors.imu_accel_noise_density = 5e-2;
  sensors.imu_accel_random_walk = 6e-3;
  sensors.imu_accel_bias_sigma = 0.07;
  EstimatorConfig estimator;
  estimator.initial_position_sigma_m = 1.5;
  estimator.initial_velocity_sigma_mps = 0.3;
  estimator.initial_attitude_sigma_rad = 0.2;
  estimator.position_gate = 20.0;
  estimator.altimeter_gate = 12.0;
  estimator.history_s = 0.8;
  const EkfConfig c = EkfConfig::from(sensors, estimator);
  EXPECT_EQ(c.gyro_noise_density, 1e-3);
  EXPECT_EQ(c.gyro_random_walk, 2e-4);
  EXPECT_EQ(c.initial_gyro_bias_sigma, 3e-3);
  EXPECT_EQ(c.accel_noise_density, 5e-2);
  EXPECT_EQ(c.accel_random_walk, 6e-3);
  EXPECT_EQ(c.initial_accel_bias_sigma, 0.07);
  EXPECT_EQ(c.initial_position_sigma_m, 1.5);
  EXPECT_EQ(c.initial_velocity_sigma_mps, 0.3);
  EXPECT_EQ(c.initial_attitude_sigma_rad, 0.2);
  EXPECT_EQ(c.position_gate, 20.0);
  EXPECT_EQ(c.altimeter_gate, 12.0);
  EXPECT_EQ(c.history_s, 0.8);
}

}  // namespace
}  // namespace uav::estimator
