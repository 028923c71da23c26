// Unit tests of the navigation sensors (uav::sensors::NavigationSensors): the IMU's exact mean
// rate and specific force from known motions, its white noise and bias random walk against their
// densities, the position fix's ticks, latency and noise, the altimeter's, seeding, the
// independence of the sensors' streams, and validation.
//
// Statistical bounds: n independent Gaussian samples give a sample standard deviation with
// relative standard error 1 / sqrt(2 n), a sample variance 2 / sqrt(2 n) = sqrt(2 / n), and a
// sample mean sigma / sqrt(n); every bound below is at least four standard errors.
#include "sensors/navigation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::sensors {
namespace {

using math::Mat3;
using math::Vec3;

constexpr double kRate = 100.0;  // [Hz] run and sensors
constexpr double kDt = 1.0 / kRate;

// Every noise figure off: the sensors then report the exact quantities of the header.
SensorsConfig ideal_imu() {
  SensorsConfig c;
  c.imu = true;
  c.imu_gyro_noise_density = c.imu_gyro_random_walk = c.imu_gyro_bias_sigma = 0.0;
  c.imu_accel_noise_density = c.imu_accel_random_walk = c.imu_accel_bias_sigma = 0.0;
  return c;
}

VehicleSample state(std::int64_t tick, double time_s, const Vec3& position = Vec3::Zero(),
                    const Vec3& velocity = Vec3::Zero(), const Vec3& euler = Vec3::Zero(),
                    const Vec3& rates = Vec3::Zero()) {
  VehicleSample s;
  s.tick = tick;
  s.time_s = time_s;
  s.position_m = position;
  s.velocity_mps = velocity;
  s.euler_rad = euler;
  s.body_rates_radps = rates;
  return s;
}

VehicleSample hover(std::int64_t tick, double dt = kDt) {
  return state(tick, tick * dt, Vec3(0.3, -0.2, 1.5), Vec3::Zero(), Vec3(0.0, 0.0, 0.7));
}

Mat3 exp_so3(const Vec3& v) {
  const double a = v.norm();
  return a == 0.0 ? Mat3::Identity() : Mat3(Eigen::AngleAxisd(a, v / a).toRotationMatrix());
}

TEST(ImuTest, HoverReadsGravityUpAndNoRate) {
  // GIVEN an ideal IMU on a vehicle hovering level (yawed 0.7 rad)
  NavigationSensors nav(ideal_imu(), kRate, kDt);
  for (std::int64_t k = 0; k < 20; ++k) {
    const NavigationReadings r = nav.step(hover(k));
    ASSERT_TRUE(r.imu.has_value());
    // THEN every sample, the first (no interval) included, reads the specific force (0, 0, g)
    // in the body frame and no rate
    EXPECT_LT((r.imu->accel_mps2 - Vec3(0.0, 0.0, math::kGravity)).norm(), 1e-12) << k;
    EXPECT_LT(r.imu->gyro_radps.norm(), 1e-12) << k;
    EXPECT_EQ(r.imu->tick, k);
    EXPECT_DOUBLE_EQ(r.imu->time_s, k * kDt);
    // (the interval is the difference of the states' times, here k dt - (k - 1) dt)
    EXPECT_NEAR(r.imu->dt_s, k == 0 ? 0.0 : kDt, 1e-15);
    // AND nothing else is on
    EXPECT_FALSE(r.fix.has_value());
    EXPECT_FALSE(r.altimeter.has_value());
  }
}

TEST(ImuTest, ConstantRateSpinGivesTheRateAndTheMidIntervalAttitude) {
  // GIVEN a vehicle at rest in position, spinning at a constant body rate about a skew axis from
  // a tilted attitude, R(t) = R0 exp(omega t), sampled as ZYX angles every 10 ms
  const Vec3 omega(0.3, -0.5, 1.2);
  const Mat3 r0 = math::rotation_from_euler(Vec3(0.1, -0.2, 0.5));
  const auto attitude = [&](double t) { return Mat3(r0 * exp_so3(omega * t)); };
  NavigationSensors nav(ideal_imu(), kRate, kDt);
  double worst_gyro = 0.0, worst_accel = 0.0;
  for (std::int64_t k = 0; k <= 100; ++k) {
    const double t = k * kDt;
    const NavigationReadings r = nav.step(state(k, t, Vec3(1.0, 2.0, 1.0), Vec3::Zero(),
                                                math::euler_from_rotation(attitude(t)), omega));
    ASSERT_TRUE(r.imu.has_value());
    if (k == 0) {
      // THEN the first sample is the instantaneous rate and gravity in the body frame
      EXPECT_LT((r.imu->gyro_radps - omega).norm(), 1e-15);
      EXPECT_LT((r.imu->accel_mps2 - attitude(0).transpose() * Vec3(0, 0, math::kGravity)).norm(),
                1e-12);
      continue;
    }
    // AND every later one the exact rate (the log of the interval's rotation over dt) and the
    // specific force of rest resolved at the attitude of the interval's midpoint
    worst_gyro = std::max(worst_gyro, (r.imu->gyro_radps - omega).norm());
    const Vec3 expected = attitude(t - 0.5 * kDt).transpose() * Vec3(0.0, 0.0, math::kGravity);
    worst_accel = std::max(worst_accel, (r.imu->accel_mps2 - expected).norm());
  }
  // (rounding of the Euler round trip, ~1e-16 rad, over dt = 0.01 s)
  EXPECT_LT(worst_gyro, 1e-11);
  EXPECT_LT(worst_accel, 1e-11);
}

TEST(ImuTest, ConstantAccelerationGivesItsSpecificForce) {
  // GIVEN a vehicle at a fixed tilted attitude accelerating at a constant a (world frame)
  const Vec3 a(1.0, -2.0, 0.5);
  const Vec3 euler(0.2, 0.1, -0.4);
  const Mat3 r = math::rotation_from_euler(euler);
  NavigationSensors nav(ideal_imu(), kRate, kDt);
  for (std::int64_t k = 0; k <= 50; ++k) {
    const double t = k * kDt;
    const Vec3 v0(0.5, 0.0, 0.0);
    const NavigationReadings out =
        nav.step(state(k, t, v0 * t + 0.5 * a * t * t, v0 + a * t, euler));
    // THEN after the first sample (at rest: gravity only) the accelerometer reads R^T (a - g)
    // and the gyro nothing
    const Vec3 expected =
        r.transpose() * ((k == 0 ? Vec3::Zero() : a) + Vec3(0.0, 0.0, math::kGravity));
    EXPECT_LT((out.imu->accel_mps2 - expected).norm(), 1e-11) << k;
    EXPECT_LT(out.imu->gyro_radps.norm(), 1e-12) << k;
  }
}

TEST(ImuTest, WhiteNoiseHasTheDensityTimesTheSquareRootOfTheRate) {
  // GIVEN the default IMU (PX4's ADIS16448 figures) without bias walk, at 200 Hz, hovering
  SensorsConfig c;
  c.imu = true;
  c.imu_gyro_random_walk = c.imu_accel_random_walk = 0.0;
  const double rate = 200.0;
  NavigationSensors nav(c, rate, 1.0 / rate);
  const Vec3 gyro_bias = nav.gyro_bias(), accel_bias = nav.accel_bias();
  // (the turn-on bias is drawn: not zero)
  EXPECT_GT(gyro_bias.norm(), 0.0);
  EXPECT_GT(accel_bias.norm(), 0.0);
  const int n = 20000;
  Vec3 gyro_sum = Vec3::Zero(), gyro_sq = Vec3::Zero(), accel_sum = Vec3::Zero(),
       accel_sq = Vec3::Zero();
  for (int k = 0; k < n; ++k) {
    const ImuReading r = *nav.step(hover(k, 1.0 / rate)).imu;
    const Vec3 eg = r.gyro_radps;
    const Vec3 ea = r.accel_mps2 - Vec3(0.0, 0.0, math::kGravity);
    gyro_sum += eg;
    gyro_sq += eg.cwiseProduct(eg);
    accel_sum += ea;
    accel_sq += ea.cwiseProduct(ea);
  }
  // THEN each axis's noise has standard deviation density * sqrt(rate) (gyro 4.79e-3 rad/s,
  // accelerometer 0.0566 m/s^2): relative standard error 1 / sqrt(40000) = 0.5%; allow 2.5%
  const double gyro_sigma = c.imu_gyro_noise_density * std::sqrt(rate);
  const double accel_sigma = c.imu_accel_noise_density * std::sqrt(rate);
  for (int a = 0; a < 3; ++a) {
    const double gm = gyro_sum[a] / n, am = accel_sum[a] / n;
    const double gs = std::sqrt(gyro_sq[a] / n - gm * gm),
                 as = std::sqrt(accel_sq[a] / n - am * am);
    std::printf("axis %d: gyro std %.4g (expected %.4g), accel std %.4g (expected %.4g)\n", a, gs,
                gyro_sigma, as, accel_sigma);
    EXPECT_NEAR(gs / gyro_sigma, 1.0, 0.025) << a;
    EXPECT_NEAR(as / accel_sigma, 1.0, 0.025) << a;
    // AND it is centred on the (constant) turn-on bias: four standard errors sigma / sqrt(n)
    EXPECT_NEAR(gm, gyro_bias[a], 4.0 * gyro_sigma / std::sqrt(n)) << a;
    EXPECT_NEAR(am, accel_bias[a], 4.0 * accel_sigma / std::sqrt(n)) << a;
  }
  // AND without a walk the bias stays where it started
  EXPECT_EQ(nav.gyro_bias(), gyro_bias);
  EXPECT_EQ(nav.accel_bias(), accel_bias);
}

TEST(ImuTest, BiasWalksWithVarianceRandomWalkSquaredTimesTime) {
  // GIVEN 2000 IMUs of different seeds with a bias walk only (no white noise, no turn-on bias)
  SensorsConfig c = ideal_imu();
  c.imu_gyro_random_walk = 3.88e-5;
  c.imu_accel_random_walk = 6.0e-3;
  const int fleet = 2000;
  // Pooled over the three axes: 6000 independent samples of each bias at each time.
  double gyro_sq[2] = {0, 0}, accel_sq[2] = {0, 0};
  const std::int64_t checks[2] = {50, 200};  // steps: t = 0.5 s and 2.0 s
  for (int i = 0; i < fleet; ++i) {
    c.noise_seed = static_cast<std::uint32_t>(i + 1);
    NavigationSensors nav(c, kRate, kDt);
    for (std::int64_t k = 0; k <= checks[1]; ++k) {
      const ImuReading r = *nav.step(hover(k)).imu;
      // (the readings carry the bias, and only the bias)
      ASSERT_LT((r.gyro_radps - nav.gyro_bias()).norm(), 1e-15);
      for (int j = 0; j < 2; ++j) {
        if (k != checks[j]) continue;
        gyro_sq[j] += nav.gyro_bias().squaredNorm();
        accel_sq[j] += nav.accel_bias().squaredNorm();
      }
    }
  }
  // THEN the biases' variance is random_walk^2 t at both times (the first sample has no
  // interval, so step k is at t = k dt of walk): relative standard error sqrt(2 / 6000) = 1.8%;
  // allow 8%
  for (int j = 0; j < 2; ++j) {
    const double t = checks[j] * kDt;
    const double gyro_var = gyro_sq[j] / (3.0 * fleet), accel_var = accel_sq[j] / (3.0 * fleet);
    std::printf("t = %.2f s: gyro bias var / (rw^2 t) = %.4f, accel %.4f\n", t,
                gyro_var / (c.imu_gyro_random_walk * c.imu_gyro_random_walk * t),
                accel_var / (c.imu_accel_random_walk * c.imu_accel_random_walk * t));
    EXPECT_NEAR(gyro_var / (c.imu_gyro_random_walk * c.imu_gyro_random_walk * t), 1.0, 0.08);
    EXPECT_NEAR(accel_var / (c.imu_accel_random_walk * c.imu_accel_random_walk * t), 1.0, 0.08);
  }
}

TEST(ImuTest, TurnOnBiasHasItsSigma) {
  // GIVEN 4000 default IMUs of different seeds
  SensorsConfig c;
  c.imu = true;
  double gyro_sq = 0.0, accel_sq = 0.0;
  const int fleet = 4000;
  for (int i = 0; i < fleet; ++i) {
    c.noise_seed = static_cast<std::uint32_t>(i + 1);
    const NavigationSensors nav(c, kRate, kDt);
    gyro_sq += nav.gyro_bias().squaredNorm();
    accel_sq += nav.accel_bias().squaredNorm();
  }
  // THEN the turn-on biases have standard deviation bias_sigma per axis (12000 samples: relative
  // standard error 0.65%; allow 3%)
  EXPECT_NEAR(std::sqrt(gyro_sq / (3.0 * fleet)) / c.imu_gyro_bias_sigma, 1.0, 0.03);
  EXPECT_NEAR(std::sqrt(accel_sq / (3.0 * fleet)) / c.imu_accel_bias_sigma, 1.0, 0.03);
}

// A vehicle moving along a line, p(t) = (1 + t, 2 - 2 t, 1 + 0.5 t), at tick k of a run at
// run_rate_hz.
VehicleSample moving(std::int64_t tick, double run_rate_hz = kRate) {
  const double t = tick / run_rate_hz;
  return state(tick, t, Vec3(1.0 + t, 2.0 - 2.0 * t, 1.0 + 0.5 * t), Vec3(1.0, -2.0, 0.5));
}

TEST(PositionFixTest, ComesOnItsTicksMeasuredLatencyEarlier) {
  // GIVEN a noiseless 10 Hz fix in a 100 Hz run, 32 ms late (rounded to 3 steps)
  SensorsConfig c;
  c.position_rate_hz = 10.0;
  c.position_latency_s = 0.032;
  c.position_sigma_m = {0.0, 0.0, 0.0};
  NavigationSensors nav(c, kRate, kDt);
  int fixes = 0;
  for (std::int64_t k = 0; k < 100; ++k) {
    const NavigationReadings r = nav.step(moving(k));
    EXPECT_FALSE(r.imu.has_value());
    // THEN a fix comes exactly on the ticks that are multiples of 10
    ASSERT_EQ(r.fix.has_value(), k % 10 == 0) << k;
    if (!r.fix) continue;
    ++fixes;
    EXPECT_EQ(r.fix->tick, k);
    EXPECT_DOUBLE_EQ(r.fix->time_s, k * kDt);
    // AND it carries the time of the state 3 steps back (the oldest, tick 0, before that exists)
    // and that state's true position
    const std::int64_t measured = std::max<std::int64_t>(k - 3, 0);
    EXPECT_DOUBLE_EQ(r.fix->measurement_time_s, measured * kDt) << k;
    EXPECT_LT((r.fix->position_m - moving(measured).position_m).norm(), 1e-15) << k;
    EXPECT_EQ(r.fix->sigma_m, Vec3::Zero());
  }
  EXPECT_EQ(fixes, 10);
}

TEST(PositionFixTest, LatencyCountsTheSensorsOwnSteps) {
  // GIVEN sensors stepping every second tick of a 100 Hz run (50 Hz), a 25 Hz fix 40 ms late
  // (2 sensors steps)
  SensorsConfig c;
  c.position_rate_hz = 25.0;
  c.position_latency_s = 0.04;
  c.position_sigma_m = {0.0, 0.0, 0.0};
  NavigationSensors nav(c, kRate, 2 * kDt);
  for (std::int64_t k = 0; k < 40; k += 2) {
    const NavigationReadings r = nav.step(moving(k));
    // THEN fixes come on the multiples of 4 ticks, measured 4 ticks (two steps) earlier
    ASSERT_EQ(r.fix.has_value(), k % 4 == 0) << k;
    if (!r.fix) continue;
    const std::int64_t measured = std::max<std::int64_t>(k - 4, 0);
    EXPECT_DOUBLE_EQ(r.fix->measurement_time_s, measured * kDt) << k;
    EXPECT_LT((r.fix->position_m - moving(measured).position_m).norm(), 1e-15) << k;
  }
}

// Per-axis mean and standard deviation of n samples.
struct Spread {
  Vec3 sum = Vec3::Zero(), sq = Vec3::Zero();
  int n = 0;
  void add(const Vec3& e) {
    sum += e;
    sq += e.cwiseProduct(e);
    ++n;
  }
  Vec3 mean() const { return sum / n; }
  Vec3 stddev() const { return (sq / n - mean().cwiseProduct(mean())).cwiseMax(0.0).cwiseSqrt(); }
};

TEST(PositionFixTest, NoiseHasTheDeclaredSigmaPerAxis) {
  // GIVEN the default fix noise (3, 3, 5 cm) at 100 Hz with 50 ms latency
  SensorsConfig c;
  c.position_rate_hz = 100.0;
  c.position_latency_s = 0.05;
  NavigationSensors nav(c, kRate, kDt);
  Spread s;
  for (std::int64_t k = 0; k < 8000; ++k) {
    const PositionReading f = *nav.step(moving(k)).fix;
    const auto measured = static_cast<std::int64_t>(std::lround(f.measurement_time_s * kRate));
    s.add(f.position_m - moving(measured).position_m);
    EXPECT_EQ(f.sigma_m, Vec3(0.03, 0.03, 0.05));
  }
  // THEN the error's standard deviation is the declared sigma on each axis (8000 samples:
  // relative standard error 0.8%; allow 4%) and its mean zero (four standard errors)
  const Vec3 sigma(0.03, 0.03, 0.05);
  std::printf("fix error std %.5f %.5f %.5f\n", s.stddev().x(), s.stddev().y(), s.stddev().z());
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(s.stddev()[a] / sigma[a], 1.0, 0.04) << a;
    EXPECT_NEAR(s.mean()[a], 0.0, 4.0 * sigma[a] / std::sqrt(s.n)) << a;
  }
}

TEST(AltimeterTest, ComesOnItsTicksWithItsSigma) {
  // GIVEN a 20 Hz altimeter in a 100 Hz run, first noiseless
  SensorsConfig c;
  c.altimeter_rate_hz = 20.0;
  c.altimeter_sigma_m = 0.0;
  {
    NavigationSensors nav(c, kRate, kDt);
    for (std::int64_t k = 0; k < 50; ++k) {
      const NavigationReadings r = nav.step(moving(k));
      // THEN a sample comes on the multiples of 5 ticks, the height of the centre of mass at
      // that very tick (no latency)
      ASSERT_EQ(r.altimeter.has_value(), k % 5 == 0) << k;
      EXPECT_FALSE(r.fix.has_value());
      if (!r.altimeter) continue;
      EXPECT_EQ(r.altimeter->tick, k);
      EXPECT_DOUBLE_EQ(r.altimeter->time_s, k * kDt);
      EXPECT_DOUBLE_EQ(r.altimeter->measurement_time_s, k * kDt);
      EXPECT_DOUBLE_EQ(r.altimeter->height_m, moving(k).position_m.z());
    }
  }
  // AND with sigma 2 cm the error has that spread (8000 samples: relative standard error 0.8%;
  // allow 4%) and zero mean
  c.altimeter_rate_hz = 100.0;
  c.altimeter_sigma_m = 0.02;
  NavigationSensors nav(c, kRate, kDt);
  Spread s;
  for (std::int64_t k = 0; k < 8000; ++k) {
    const AltimeterReading a = *nav.step(moving(k)).altimeter;
    EXPECT_EQ(a.sigma_m, 0.02);
    s.add(Vec3(a.height_m - moving(k).position_m.z(), 0.0, 0.0));
  }
  EXPECT_NEAR(s.stddev().x() / 0.02, 1.0, 0.04);
  EXPECT_NEAR(s.mean().x(), 0.0, 4.0 * 0.02 / std::sqrt(s.n));
}

// Everything on, with noise.
SensorsConfig all_on(std::uint32_t seed) {
  SensorsConfig c;
  c.noise_seed = seed;
  c.imu = true;
  c.position_rate_hz = 10.0;
  c.position_latency_s = 0.05;
  c.altimeter_rate_hz = 50.0;
  return c;
}

bool same(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), 24) == 0; }
bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Whether two readings are bit for bit the same, sensor by sensor.
struct Comparison {
  bool imu = true, fix = true, altimeter = true;
  void add(const NavigationReadings& a, const NavigationReadings& b) {
    imu = imu && a.imu.has_value() == b.imu.has_value() &&
          (!a.imu || (same(a.imu->gyro_radps, b.imu->gyro_radps) &&
                      same(a.imu->accel_mps2, b.imu->accel_mps2)));
    fix = fix && a.fix.has_value() == b.fix.has_value() &&
          (!a.fix || same(a.fix->position_m, b.fix->position_m));
    altimeter = altimeter && a.altimeter.has_value() == b.altimeter.has_value() &&
                (!a.altimeter || same(a.altimeter->height_m, b.altimeter->height_m));
  }
};

TEST(NavigationTest, SameSeedSameReadingsOtherSeedOthers) {
  // GIVEN three sensor sets, two with seed 7 and one with seed 8, on the same 200 states
  NavigationSensors a(all_on(7), kRate, kDt), b(all_on(7), kRate, kDt), c(all_on(8), kRate, kDt);
  Comparison ab, ac;
  for (std::int64_t k = 0; k < 200; ++k) {
    const VehicleSample s = moving(k);
    const NavigationReadings ra = a.step(s), rb = b.step(s), rc = c.step(s);
    ab.add(ra, rb);
    ac.add(ra, rc);
  }
  // THEN the same seed gives bit-identical readings of every sensor, another seed other readings
  // of each
  EXPECT_TRUE(ab.imu && ab.fix && ab.altimeter);
  EXPECT_FALSE(ac.imu);
  EXPECT_FALSE(ac.fix);
  EXPECT_FALSE(ac.altimeter);
}

TEST(NavigationTest, SensorsDrawFromIndependentStreams) {
  // GIVEN the same seed with only the IMU, only the fix, only the altimeter, and all three
  SensorsConfig imu_only = all_on(3), fix_only = all_on(3), altimeter_only = all_on(3);
  imu_only.position_rate_hz = imu_only.altimeter_rate_hz = 0.0;
  fix_only.imu = false;
  fix_only.altimeter_rate_hz = 0.0;
  altimeter_only.imu = false;
  altimeter_only.position_rate_hz = 0.0;
  NavigationSensors all(all_on(3), kRate, kDt), i(imu_only, kRate, kDt), f(fix_only, kRate, kDt),
      h(altimeter_only, kRate, kDt);
  bool imu_same = true, fix_same = true, altimeter_same = true;
  int imus = 0, fixes = 0, altimeters = 0;
  for (std::int64_t k = 0; k < 200; ++k) {
    const VehicleSample s = moving(k);
    const NavigationReadings ra = all.step(s), ri = i.step(s), rf = f.step(s), rh = h.step(s);
    EXPECT_FALSE(ri.fix || ri.altimeter || rf.imu || rf.altimeter || rh.imu || rh.fix);
    imus += ra.imu ? 1 : 0;
    fixes += ra.fix ? 1 : 0;
    altimeters += ra.altimeter ? 1 : 0;
    imu_same = imu_same && same(ra.imu->gyro_radps, ri.imu->gyro_radps) &&
               same(ra.imu->accel_mps2, ri.imu->accel_mps2);
    if (ra.fix) fix_same = fix_same && same(ra.fix->position_m, rf.fix->position_m);
    if (ra.altimeter) {
      altimeter_same = altimeter_same && same(ra.altimeter->height_m, rh.altimeter->height_m);
    }
  }
  // THEN each sensor's readings are bit for bit the same whether or not the others are on
  EXPECT_TRUE(imu_same);
  EXPECT_TRUE(fix_same);
  EXPECT_TRUE(altimeter_same);
  EXPECT_EQ(imus, 200);
  EXPECT_EQ(fixes, 20);
  EXPECT_EQ(altimeters, 100);
}

TEST(NavigationConfigTest, InvalidSettingsAreRefusedNamingTheValue) {
  const auto refused = [](const SensorsConfig& c, double run_rate, double step,
                          const std::string& needle) {
    try {
      NavigationSensors nav(c, run_rate, step);
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      return;
    }
    ADD_FAILURE() << "accepted, expected an error naming " << needle;
  };
  const SensorsConfig ok = all_on(1);
  refused(ok, 0.0, kDt, "rate");
  refused(ok, kRate, -0.01, "-0.01");
  refused(ok, kRate, 0.015, "0.015");  // 1.5 ticks
  SensorsConfig c = ok;
  c.imu_gyro_noise_density = -1e-4;
  refused(c, kRate, kDt, "imu_gyro_noise_density");
  c = ok;
  c.imu_accel_random_walk = -1.0;
  refused(c, kRate, kDt, "imu_accel_random_walk");
  c = ok;
  c.imu_accel_bias_sigma = std::numeric_limits<double>::quiet_NaN();
  refused(c, kRate, kDt, "imu_accel_bias_sigma");
  c = ok;
  c.position_sigma_m[2] = -0.05;
  refused(c, kRate, kDt, "-0.05");
  c = ok;
  c.position_latency_s = -0.1;
  refused(c, kRate, kDt, "position_latency_s");
  c = ok;
  c.altimeter_sigma_m = -0.02;
  refused(c, kRate, kDt, "altimeter_sigma_m");
  c = ok;
  c.position_rate_hz = -10.0;
  refused(c, kRate, kDt, "position_rate_hz");
  c = ok;
  c.position_rate_hz = 30.0;  // 3.33 ticks
  refused(c, kRate, kDt, "30");
  c = ok;
  c.altimeter_rate_hz = 37.5;  // 4 ticks, not a multiple of the sensors' 3-tick step
  refused(c, 150.0, 0.02, "altimeter_rate_hz");

  // AND a non-finite state or one that does not advance in time is refused
  NavigationSensors nav(ok, kRate, kDt);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  VehicleSample bad = moving(0);
  bad.velocity_mps.y() = nan;
  EXPECT_THROW(nav.step(bad), std::invalid_argument);
  nav.step(moving(5));
  EXPECT_THROW(nav.step(moving(5)), std::invalid_argument);
  EXPECT_THROW(nav.step(moving(4)), std::invalid_argument);
  EXPECT_NO_THROW(nav.step(moving(6)));
}

}  // namespace
}  // namespace uav::sensors
