// Unit tests of the Dryden wind (uav::dynamics::Wind): the gusts' standard deviation, mean and
// correlation (u first order, v and w the lateral second-order form) from long runs, with bounds
// derived from the estimators' standard errors; independence of the step; the gust frame; seeding;
// zero turbulence; validation.
//
// Standard errors used below, for a stationary Gaussian process of autocorrelation rho(tau) seen
// for a duration D much longer than its correlation time (T = L / V):
//   sample mean      var = sigma^2 / D * int rho            (int over all tau)
//   sample variance  var = 2 sigma^4 / D * int rho^2, so the relative error of the sample
//                    standard deviation is sqrt(int rho^2 / (2 D))
// u (rho = e^-|tau|/T): int rho = 2 T, int rho^2 = T. v, w (rho = (1 - |tau| / 2T) e^-|tau|/T):
// int rho = T, int rho^2 = 5 T / 8. Sample autocorrelation at lag T (Bartlett): for u its
// variance is (1 - 3 e^-2) T / D; the lateral form's is of the same size, bounded here by T / D.
#include "dynamics/wind.hpp"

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

namespace uav::dynamics {
namespace {

using math::Vec3;

// Per axis: mean, standard deviation and autocorrelation at the requested lags, accumulated on
// the fly (a run is millions of steps).
class AxisStats {
 public:
  explicit AxisStats(std::vector<std::size_t> lags)
      : lags_(std::move(lags)), cross_(lags_.size(), 0.0), ring_(max_lag() + 1, 0.0) {}

  void add(double x) {
    sum_ += x;
    sum_sq_ += x * x;
    // ring_ holds the last max_lag + 1 values; x_{n - k} is at (n - k) mod size.
    ring_[n_ % ring_.size()] = x;
    for (std::size_t i = 0; i < lags_.size(); ++i) {
      if (n_ >= lags_[i]) cross_[i] += x * ring_[(n_ - lags_[i]) % ring_.size()];
    }
    ++n_;
  }
  double mean() const { return sum_ / static_cast<double>(n_); }
  double variance() const { return sum_sq_ / static_cast<double>(n_) - mean() * mean(); }
  double stddev() const { return std::sqrt(variance()); }
  double autocorrelation(std::size_t i) const {
    const double c = cross_[i] / static_cast<double>(n_ - lags_[i]) - mean() * mean();
    return c / variance();
  }

 private:
  std::size_t max_lag() const {
    std::size_t m = 0;
    for (const std::size_t l : lags_) m = std::max(m, l);
    return m;
  }
  std::vector<std::size_t> lags_;
  std::vector<double> cross_;
  std::vector<double> ring_;
  std::size_t n_ = 0;
  double sum_ = 0.0, sum_sq_ = 0.0;
};

// Mean wind 5 m/s along world x (so u = x, v = y, w = z), sigma 1.5 m/s, the low-altitude
// length scales: T_u = T_v = 11.6 / 5 = 2.32 s, T_w = 1.5 / 5 = 0.3 s.
WindConfig gusty(std::uint32_t seed = 1) {
  WindConfig c;
  c.mean_mps = {5.0, 0.0, 0.0};
  c.gust_sigma_mps = 1.5;
  c.length_horizontal_m = 11.6;
  c.length_vertical_m = 1.5;
  c.seed = seed;
  return c;
}
constexpr double kTu = 11.6 / 5.0;
constexpr double kTw = 1.5 / 5.0;

struct RunStats {
  AxisStats u, v, w;
  double lag_u_s[2], lag_w_s[2];  // [s] the lags, whole steps (within half a step of T, 2T)
};

// Runs the wind for duration_s at dt_s, recording each world axis with lags of one and two
// correlation times (u, v: T_u; w: T_w).
RunStats run(const WindConfig& c, double dt_s, double duration_s) {
  const auto lag = [dt_s](double t) { return static_cast<std::size_t>(std::lround(t / dt_s)); };
  RunStats s{AxisStats({lag(kTu), lag(2 * kTu)}),
             AxisStats({lag(kTu), lag(2 * kTu)}),
             AxisStats({lag(kTw), lag(2 * kTw)}),
             {lag(kTu) * dt_s, lag(2 * kTu) * dt_s},
             {lag(kTw) * dt_s, lag(2 * kTw) * dt_s}};
  Wind wind(c, dt_s);
  const auto steps = static_cast<std::int64_t>(std::lround(duration_s / dt_s));
  for (std::int64_t k = 0; k < steps; ++k) {
    const Vec3 v = wind.velocity();
    s.u.add(v.x());
    s.v.add(v.y());
    s.w.add(v.z());
    wind.step();
  }
  return s;
}

// 20000 s is 8600 u correlation times: the u standard deviation's relative standard error is
// sqrt(T_u / (2 D)) = 0.76% (v 0.60%, w 0.27%), so a 3% bound is four standard errors or more.
constexpr double kDuration = 20000.0;
constexpr double kStdBound = 0.03;  // relative

void expect_dryden_statistics(const RunStats& s, const std::string& what) {
  const double sigma = 1.5;
  SCOPED_TRACE(what);
  // Standard deviation: sigma on every axis, at the bound justified above.
  EXPECT_NEAR(s.u.stddev() / sigma, 1.0, kStdBound);
  EXPECT_NEAR(s.v.stddev() / sigma, 1.0, kStdBound);
  EXPECT_NEAR(s.w.stddev() / sigma, 1.0, kStdBound);
  // Mean: the configured one, within four standard errors sigma sqrt(int rho / D).
  EXPECT_NEAR(s.u.mean(), 5.0, 4.0 * sigma * std::sqrt(2.0 * kTu / kDuration));  // 0.09 m/s
  EXPECT_NEAR(s.v.mean(), 0.0, 4.0 * sigma * std::sqrt(kTu / kDuration));        // 0.065
  EXPECT_NEAR(s.w.mean(), 0.0, 4.0 * sigma * std::sqrt(kTw / kDuration));        // 0.023
  // Correlation: u first order, e^-1 at one correlation time and e^-2 at two; v and w the
  // lateral form (1 - tau / 2T) e^-tau/T, e^-1 / 2 at one and exactly 0 at two (the zero that
  // tells the second-order form from a first-order one). Evaluated at the lags in whole steps
  // (at dt 0.05, 2.30 s for T_u = 2.32 s); four standard errors sqrt(T / D).
  const auto first = [](double tau, double t) { return std::exp(-tau / t); };
  const auto lateral = [](double tau, double t) {
    return (1.0 - tau / (2.0 * t)) * std::exp(-tau / t);
  };
  const double bound_u = 4.0 * std::sqrt(kTu / kDuration);                   // 0.043
  const double bound_w = 4.0 * std::sqrt(kTw / kDuration);                   // 0.015
  EXPECT_NEAR(s.u.autocorrelation(0), first(s.lag_u_s[0], kTu), bound_u);    // e^-1
  EXPECT_NEAR(s.u.autocorrelation(1), first(s.lag_u_s[1], kTu), bound_u);    // e^-2
  EXPECT_NEAR(s.v.autocorrelation(0), lateral(s.lag_u_s[0], kTu), bound_u);  // e^-1 / 2
  EXPECT_NEAR(s.v.autocorrelation(1), lateral(s.lag_u_s[1], kTu), bound_u);  // 0
  EXPECT_NEAR(s.w.autocorrelation(0), lateral(s.lag_w_s[0], kTw), bound_w);
  EXPECT_NEAR(s.w.autocorrelation(1), lateral(s.lag_w_s[1], kTw), bound_w);
}

void print(const RunStats& s, const std::string& what) {
  std::printf(
      "%s: std u %.4f v %.4f w %.4f (sigma 1.5); mean u %.4f v %.4f w %.4f; rho(T) u %.4f v %.4f "
      "w %.4f; rho(2T) u %.4f v %.4f w %.4f\n",
      what.c_str(), s.u.stddev(), s.v.stddev(), s.w.stddev(), s.u.mean(), s.v.mean(), s.w.mean(),
      s.u.autocorrelation(0), s.v.autocorrelation(0), s.w.autocorrelation(0),
      s.u.autocorrelation(1), s.v.autocorrelation(1), s.w.autocorrelation(1));
}

TEST(WindTest, DrydenStatisticsAtTheRunRate) {
  // GIVEN 5 m/s of mean wind along x with sigma 1.5 m/s gusts, stepped at 100 Hz for 20000 s
  const RunStats s = run(gusty(), 0.01, kDuration);
  print(s, "dt 0.01");
  // THEN each axis has standard deviation sigma, the configured mean and the Dryden correlation
  // of its form (u along the mean: first order; v across it and w: second order)
  expect_dryden_statistics(s, "dt 0.01");
}

TEST(WindTest, StatisticsDoNotDependOnTheStep) {
  // GIVEN the same wind stepped at 200 Hz and at 20 Hz (the discretisation is exact, not an
  // Euler step whose variance would depend on dt)
  const RunStats fine = run(gusty(2), 0.005, kDuration);
  const RunStats coarse = run(gusty(3), 0.05, kDuration);
  print(fine, "dt 0.005");
  print(coarse, "dt 0.05");
  // THEN both show the same statistics as at 100 Hz
  expect_dryden_statistics(fine, "dt 0.005");
  expect_dryden_statistics(coarse, "dt 0.05");
  // AND the standard deviations at 200 Hz and at 100 Hz agree (their difference has a standard
  // error of at most 0.76% sqrt(2) = 1.1% on u; allow 4%)
  const RunStats base = run(gusty(), 0.01, kDuration);
  EXPECT_NEAR(fine.u.stddev() / base.u.stddev(), 1.0, 0.04);
  EXPECT_NEAR(fine.v.stddev() / base.v.stddev(), 1.0, 0.04);
  EXPECT_NEAR(fine.w.stddev() / base.w.stddev(), 1.0, 0.04);
}

TEST(WindTest, ExtremeStepsStayWellPosed) {
  // GIVEN the extremes of step against time constant: 1 kHz with L = 2000 m in a calm
  // (dt / T = 5e-7), 10 Hz with L = 0.1 m in 50 m/s (dt / T = 50), and a 1 s step with L = 0.1 m
  // in 87 m/s (dt / T = 870, where a single Van Loan exponential overflows)
  WindConfig slow;
  slow.gust_sigma_mps = 1.0;
  slow.length_horizontal_m = slow.length_vertical_m = 2000.0;
  WindConfig fast;
  fast.mean_mps = {50.0, 0.0, 0.0};
  fast.gust_sigma_mps = 1.0;
  fast.length_horizontal_m = fast.length_vertical_m = 0.1;
  WindConfig storm = fast;
  storm.mean_mps = {50.0, 50.0, 50.0};
  // THEN all discretise (the noise covariance stays positive definite) and give finite winds
  Wind a(slow, 0.001), b(fast, 0.1), c(storm, 1.0);
  AxisStats bu({1}), bv({1}), cw({1});
  for (int k = 0; k < 20000; ++k) {
    ASSERT_TRUE(a.velocity().allFinite());
    ASSERT_TRUE(b.velocity().allFinite());
    ASSERT_TRUE(c.velocity().allFinite());
    bu.add(b.velocity().x());
    bv.add(b.velocity().y());
    cw.add(c.velocity().z());
    a.step();
    b.step();
    c.step();
  }
  // AND at dt / T >= 50 successive samples are practically independent draws of sigma (20000 of
  // them: relative standard error 0.5%; allow 3%) with a lag-one correlation of e^-50 ~ 0
  // (standard error 1 / sqrt(20000) = 0.007; allow 0.03)
  for (const AxisStats* s : {&bu, &bv, &cw}) {
    EXPECT_NEAR(s->stddev(), 1.0, 0.03);
    EXPECT_NEAR(s->autocorrelation(0), 0.0, 0.03);
  }
}

TEST(WindTest, StartsStationaryWithoutSpinUp) {
  // GIVEN 4000 winds of different seeds
  AxisStats first_u({}), first_v({}), first_w({}), later_v({});
  for (std::uint32_t seed = 1; seed <= 4000; ++seed) {
    Wind wind(gusty(seed), 0.01);
    const Vec3 g = wind.velocity() - wind.mean();
    first_u.add(g.x());
    first_v.add(g.y());
    first_w.add(g.z());
    for (int k = 0; k < 50; ++k) wind.step();
    later_v.add(wind.velocity().y());
  }
  // THEN across them the gust of the very first step already has standard deviation sigma on
  // each axis (independent samples: relative standard error 1 / sqrt(2 * 4000) = 1.1%; allow
  // 5%), as it has half a second later: the state starts at a draw of its stationary law
  for (const AxisStats* s : {&first_u, &first_v, &first_w, &later_v}) {
    EXPECT_NEAR(s->stddev() / 1.5, 1.0, 0.05);
  }
}

bool same_bits(const Vec3& a, const Vec3& b) { return std::memcmp(a.data(), b.data(), 24) == 0; }

TEST(WindTest, SameSeedSameGustsOtherSeedOthers) {
  // GIVEN three winds, two with seed 7 and one with seed 8
  Wind a(gusty(7), 0.01), b(gusty(7), 0.01), c(gusty(8), 0.01);
  bool all_same = true;
  int differing = 0;
  for (int k = 0; k < 1000; ++k) {
    all_same = all_same && same_bits(a.velocity(), b.velocity());
    differing += same_bits(a.velocity(), c.velocity()) ? 0 : 1;
    a.step();
    b.step();
    c.step();
  }
  // THEN the same seed gives bit-identical winds, another seed a different wind at every step
  // (from the first: the initial state is a draw too)
  EXPECT_TRUE(all_same);
  EXPECT_EQ(differing, 1000);
}

TEST(WindTest, NoTurbulenceIsExactlyTheMean) {
  // GIVEN a mean wind with sigma 0
  WindConfig c;
  c.mean_mps = {1.0, -2.0, 0.5};
  c.gust_sigma_mps = 0.0;
  Wind wind(c, 0.01);
  EXPECT_TRUE(c.enabled());
  // THEN every step's wind is the mean, bit for bit
  for (int k = 0; k < 1000; ++k) {
    ASSERT_TRUE(same_bits(wind.velocity(), Vec3(1.0, -2.0, 0.5))) << k;
    wind.step();
  }
  EXPECT_TRUE(same_bits(wind.mean(), Vec3(1.0, -2.0, 0.5)));
  // AND the default configuration is calm: no wind at all, and disabled
  Wind calm(WindConfig{}, 0.01);
  EXPECT_FALSE(WindConfig{}.enabled());
  for (int k = 0; k < 10; ++k, calm.step()) EXPECT_EQ(calm.velocity(), Vec3::Zero());
}

TEST(WindTest, GustFrameFollowsTheMeanWindsHorizontalDirection) {
  // GIVEN two winds of the same speed 5 m/s and seed, one along x and one towards (3, 4)
  WindConfig along_x = gusty(11), oblique = gusty(11);
  oblique.mean_mps = {3.0, 4.0, 0.0};
  Wind a(along_x, 0.01), b(oblique, 0.01);
  // AND two more: 13 m/s along x and (12, 0, 5) m/s, whose vertical part must not tilt the frame
  WindConfig fast_x = gusty(12), climbing = gusty(12);
  fast_x.mean_mps = {13.0, 0.0, 0.0};
  climbing.mean_mps = {12.0, 0.0, 5.0};
  Wind c(fast_x, 0.01), d(climbing, 0.01);
  // AND two calm-horizon winds (V = 1 m/s for both): none and 0.5 m/s straight up
  WindConfig none = gusty(13), up = gusty(13);
  none.mean_mps = {0.0, 0.0, 0.0};
  up.mean_mps = {0.0, 0.0, 0.5};
  Wind e(none, 0.01), f(up, 0.01);
  // (rotation about z by atan2(4, 3): u = (0.6, 0.8, 0), v = (-0.8, 0.6, 0), w = z)
  Eigen::Matrix3d rz;
  rz << 0.6, -0.8, 0.0, 0.8, 0.6, 0.0, 0.0, 0.0, 1.0;
  double worst_rotated = 0.0, worst_climbing = 0.0, worst_calm = 0.0;
  for (int k = 0; k < 2000; ++k) {
    // THEN the oblique wind's gust is the x wind's gust turned onto its direction: u along the
    // mean (the x wind's u is world x, as its statistics show), v to its left, w up
    worst_rotated = std::max(worst_rotated,
                             ((b.velocity() - b.mean()) - rz * (a.velocity() - a.mean())).norm());
    // AND a vertical part of the mean changes only the carrying speed, never the frame
    worst_climbing =
        std::max(worst_climbing, ((d.velocity() - d.mean()) - (c.velocity() - c.mean())).norm());
    // AND without a horizontal mean the frame is world x, y, z
    worst_calm =
        std::max(worst_calm, ((f.velocity() - f.mean()) - (e.velocity() - e.mean())).norm());
    for (Wind* w : {&a, &b, &c, &d, &e, &f}) w->step();
  }
  EXPECT_LT(worst_rotated, 1e-12);
  EXPECT_LT(worst_climbing, 1e-12);
  EXPECT_LT(worst_calm, 1e-12);
  EXPECT_GT((a.velocity() - a.mean()).norm(), 0.0);  // (not trivially zero gusts)
}

TEST(WindTest, InvalidSettingsAreRefusedNamingTheValue) {
  const auto refused = [](const WindConfig& c, double dt, const std::string& needle) {
    try {
      Wind w(c, dt);
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      return;
    }
    ADD_FAILURE() << "accepted, expected an error naming " << needle;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  refused(gusty(), 0.0, "dt");
  refused(gusty(), -0.01, "-0.01");
  refused(gusty(), nan, "dt");
  WindConfig c = gusty();
  c.length_horizontal_m = 0.0;
  refused(c, 0.01, "length_horizontal_m");
  c = gusty();
  c.length_vertical_m = -1.5;
  refused(c, 0.01, "-1.5");
  c = gusty();
  c.gust_sigma_mps = -0.25;
  refused(c, 0.01, "-0.25");
  c = gusty();
  c.mean_mps[1] = nan;
  refused(c, 0.01, "mean_mps");
}

}  // namespace
}  // namespace uav::dynamics
