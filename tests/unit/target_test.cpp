// The scripted target: constant speed along the path, heading tangent to the motion.
#include <gtest/gtest.h>

#include <cmath>

#include "target/scripted.hpp"

namespace uav::target {
namespace {

TargetConfig sine() {
  TargetConfig c;
  c.kind = TargetKind::kSine;
  c.speed_mps = 0.8;
  c.amplitude_m = 1.0;
  c.wavelength_m = 8.0;
  return c;
}

TEST(ScriptedTarget, LineWalksAtSpeedAlongHeading) {
  TargetConfig c;
  c.kind = TargetKind::kLine;
  c.start_m = {1.0, 2.0};
  c.heading_rad = 0.5;
  c.speed_mps = 1.2;
  const ScriptedTarget t(c, 100.0);
  const TargetSample s = t.at(10.0);
  EXPECT_NEAR(s.position_m.x(), 1.0 + 12.0 * std::cos(0.5), 1e-9);
  EXPECT_NEAR(s.position_m.y(), 2.0 + 12.0 * std::sin(0.5), 1e-9);
  EXPECT_NEAR(s.yaw_rad, 0.5, 1e-12);
  EXPECT_NEAR(s.velocity_mps.norm(), 1.2, 1e-12);
  EXPECT_DOUBLE_EQ(s.yaw_rate_radps, 0.0);
}

TEST(ScriptedTarget, SineKeepsSpeedAlongTheCurve) {
  // GIVEN a sine walker WHEN positions 10 ms apart are differenced THEN the path speed is the
  // configured speed (the arc-length table, not x, is what advances at `speed`).
  const ScriptedTarget t(sine(), 100.0);
  for (double time = 0.5; time < 30.0; time += 1.7) {
    const double dt = 0.01;
    const double step = (t.at(time + dt).position_m - t.at(time).position_m).norm();
    EXPECT_NEAR(step / dt, 0.8, 1e-3) << "t = " << time;
  }
}

TEST(ScriptedTarget, SineHeadingAndYawRateAreConsistent) {
  const ScriptedTarget t(sine(), 100.0);
  for (double time = 0.5; time < 30.0; time += 1.3) {
    const double dt = 1e-3;
    const TargetSample a = t.at(time), b = t.at(time + dt);
    const math::Vec3 d = b.position_m - a.position_m;
    // Heading tangent to the motion (report section 3.7).
    EXPECT_NEAR(math::wrap_angle(std::atan2(d.y(), d.x()) - a.yaw_rad), 0.0, 2e-3);
    // Published yaw rate matches the change of heading.
    EXPECT_NEAR(math::wrap_angle(b.yaw_rad - a.yaw_rad) / dt, a.yaw_rate_radps, 2e-3);
    // Velocity is along the heading.
    EXPECT_NEAR(a.velocity_mps.x(), 0.8 * std::cos(a.yaw_rad), 1e-12);
  }
}

TEST(ScriptedTarget, StandsStillBeforeItsStartDelay) {
  TargetConfig c = sine();
  c.start_delay_s = 2.0;
  const ScriptedTarget t(c, 100.0);
  EXPECT_DOUBLE_EQ(t.at(1.5).position_m.x(), 0.0);
  EXPECT_DOUBLE_EQ(t.at(1.5).velocity_mps.norm(), 0.0);
  EXPECT_NEAR(t.at(3.0).path_length_m, 0.8, 1e-12);  // 1 s of walking at 0.8 m/s
}

TEST(ScriptedTarget, PathFollowsTheWalk) {
  const ScriptedTarget t(sine(), 100.0);
  const auto path = t.path(20.0, 0.05);
  ASSERT_EQ(path.size(), 401u);
  const math::Vec3 at25 = t.at(12.5).position_m;  // s = 10 m at t = 12.5 s
  EXPECT_NEAR((path[200] - math::Vec2(at25.x(), at25.y())).norm(), 0.0, 1e-6);
}

}  // namespace
}  // namespace uav::target
