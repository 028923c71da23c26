// metrics.json from ground truth: distance statistics after settle, tilt, clearance, collisions.
#include <gtest/gtest.h>

#include <cmath>

#include "recorder/metrics.hpp"

namespace uav::recorder {
namespace {

TickRecord record(std::int64_t k, double dt, double distance, bool saturated) {
  TickRecord r;
  r.tick = k;
  r.time_s = static_cast<double>(k) * dt;
  VehicleSample v;
  v.position_m = {-distance, 0.0, 1.5};
  TargetSample t;
  r.vehicle = v;
  r.target = t;
  r.tilt_saturated = saturated;
  return r;
}

TEST(Metrics, DistanceStatisticsIgnoreTheSettlingTime) {
  // GIVEN 10 s at 100 Hz: 5 s far off (settling), then alternating 1.1 m and 1.3 m.
  std::map<std::int64_t, TickRecord> ticks;
  for (std::int64_t k = 0; k < 1000; ++k) {
    const double d = k < 500 ? 5.0 : (k % 2 ? 1.3 : 1.1);
    ticks[k] = record(k, 0.01, d, k >= 900);
  }
  MetricsConfig c;
  c.settle_s = 5.0;
  const Metrics m = compute_metrics(ticks, c, 1000, 10.0, 2.0);
  // THEN the settling samples do not count: mean 1.2, RMS error 0.1, peak 1.3.
  EXPECT_NEAR(m.distance_mean_m, 1.2, 1e-9);
  EXPECT_NEAR(m.distance_rms_error_m, 0.1, 1e-9);
  EXPECT_NEAR(m.distance_peak_m, 1.3, 1e-12);
  EXPECT_NEAR(m.tilt_saturation_fraction, 0.2, 1e-12);  // 100 of the 500 evaluated ticks
  EXPECT_EQ(m.evaluated_ticks, 500);
  EXPECT_NEAR(m.real_time_factor, 5.0, 1e-12);
  EXPECT_FALSE(m.min_clearance_m.has_value());  // empty world: null
  EXPECT_NE(to_json(m).find("\"min_clearance_m\": null"), std::string::npos);
}

TEST(Metrics, CollisionsCountContactsNotTicks) {
  // GIVEN clearance dipping below zero twice (each for several ticks) THEN two collisions.
  std::map<std::int64_t, TickRecord> ticks;
  for (std::int64_t k = 0; k < 100; ++k) {
    TickRecord r = record(k, 0.1, 1.2, false);
    r.clearance_m = (k >= 20 && k < 25) || (k >= 60 && k < 70) ? -0.01 : 0.3 - 0.001 * k;
    ticks[k] = r;
  }
  MetricsConfig c;
  c.world_has_obstacles = true;
  const Metrics m = compute_metrics(ticks, c, 100, 10.0, 1.0);
  EXPECT_EQ(m.collisions, 2);
  ASSERT_TRUE(m.min_clearance_m.has_value());
  EXPECT_NEAR(*m.min_clearance_m, -0.01, 1e-12);
}

TEST(Metrics, TiltIsTheAngleOfTheThrustAxis) {
  std::map<std::int64_t, TickRecord> ticks;
  TickRecord r = record(600, 0.01, 1.2, false);
  r.vehicle->euler_rad = {0.3, 0.4, 2.0};
  ticks[600] = r;
  const Metrics m = compute_metrics(ticks, MetricsConfig{}, 600, 6.0, 1.0);
  EXPECT_NEAR(m.max_tilt_rad, std::acos(std::cos(0.3) * std::cos(0.4)), 1e-12);
}

}  // namespace
}  // namespace uav::recorder
