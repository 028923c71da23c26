// Unit tests of the proximity beams (uav::sensors::ProximitySensors): beam directions and order,
// ranges to known faces (exact entry into the hit voxel, not its centre), beams turning with yaw
// and tilting with roll and pitch, the range limit d0, the self-filter, and the seeded noise
// (repeatable, seed-dependent, dropout, draws independent of what is hit, unchanged by the tof
// model's arrival), the statuses, and the time-of-flight model (signal fails growing with the
// square of the range, sigma fails beyond 3 sigma, at their probabilities).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "sensors/proximity.hpp"
#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"
#include "uav/world.hpp"
#include "world_fixtures.hpp"

namespace uav::sensors {
namespace {

using math::kPi;
using math::Vec3;
using test::box;

constexpr double kRes = 0.05;
constexpr double kDeg = kPi / 180.0;

std::unique_ptr<octomap::OcTree> map_of(std::vector<Obstacle> obstacles) {
  return test::map_of(std::move(obstacles), kRes);
}

VehicleSample at(Vec3 position, double roll = 0.0, double pitch = 0.0, double yaw = 0.0) {
  VehicleSample v;
  v.position_m = position;
  v.euler_rad = Vec3(roll, pitch, yaw);
  return v;
}

// Default sensors: d0 = 1.5 m, self radius 0.35 m, no noise.
const SensorsConfig kIdeal{};

// The vehicle sits 1 cm off the voxel grid in y and z so that no beam runs along a voxel face.
const Vec3 kVehicle(0.0, 0.01, 1.01);

// A 0.4 m cube whose near face is the plane x = 1.0 (on a voxel boundary), centred on the N beam.
const Obstacle kBoxAhead = box({1.2, 0.0, 1.0}, {0.4, 0.4, 0.4});

void expect_no_hit(const BeamReading& r, double range_max, const std::string& what) {
  EXPECT_FALSE(r.hit) << what;
  EXPECT_EQ(r.range_m, range_max) << what;
  EXPECT_LT((r.hit_point_m - (r.origin_m + range_max * r.direction)).norm(), 1e-12) << what;
}

TEST(BeamDirectionTest, CompassOrderInTheBodyFrame) {
  // GIVEN the beam table
  // THEN N is forward (+x), S backward, E right (-y), W left (+y), the diagonals halfway, every
  // direction a horizontal unit vector, and the names in the report's order
  const double d = std::sqrt(0.5);
  const Vec3 expected[kBeamCount] = {{1, 0, 0},  {-1, 0, 0}, {0, -1, 0},  {0, 1, 0},
                                     {d, -d, 0}, {d, d, 0},  {-d, -d, 0}, {-d, d, 0}};
  const char* names[kBeamCount] = {"N", "S", "E", "W", "NE", "NW", "SE", "SW"};
  for (std::size_t b = 0; b < kBeamCount; ++b) {
    EXPECT_LT((beam_direction_body(b) - expected[b]).norm(), 1e-15) << b;
    EXPECT_STREQ(kBeamNames[b], names[b]);
  }
  EXPECT_THROW(beam_direction_body(kBeamCount), std::out_of_range);
}

TEST(ProximityTest, LevelBeamHitsAKnownFaceAtItsEntry) {
  // GIVEN a level vehicle 1.0 m behind the near face of a box on its N beam
  const auto map = map_of({kBoxAhead});
  ProximitySensors sensors(*map, kIdeal);
  // WHEN the beams are cast
  const auto r = sensors.cast(at(kVehicle));
  // THEN N hits at 1.0 m: the face is on a voxel boundary, so the entry into the hit voxel is the
  // face itself and the error is rounding only (the voxel centre would be 2.5 cm off)
  ASSERT_TRUE(r[kNorth].hit);
  EXPECT_NEAR(r[kNorth].range_m, 1.0, 1e-6);
  EXPECT_LT((r[kNorth].hit_point_m - Vec3(1.0, 0.01, 1.01)).norm(), 1e-6);
  EXPECT_LT((r[kNorth].origin_m - kVehicle).norm(), 1e-15);
  EXPECT_LT((r[kNorth].direction - Vec3::UnitX()).norm(), 1e-15);
  // AND no other beam sees it (NE reaches x = 1.0 at y = -0.99, beside the 0.4 m box)
  for (std::size_t b = kSouth; b < kBeamCount; ++b) expect_no_hit(r[b], 1.5, kBeamNames[b]);
}

TEST(ProximityTest, FaceOffTheGridIsWithinHalfAVoxel) {
  // GIVEN a box whose near face x = 1.02 lies inside a voxel (its centre 1.025 is in the box, so
  // the voxel from 1.00 is occupied)
  const auto map = map_of({box({1.27, 0.0, 1.0}, {0.5, 0.4, 0.4})});
  ProximitySensors sensors(*map, kIdeal);
  // WHEN N is cast
  const auto r = sensors.cast(at(kVehicle));
  // THEN the range is within half a voxel of the true face: the map cannot be finer than that
  ASSERT_TRUE(r[kNorth].hit);
  EXPECT_NEAR(r[kNorth].range_m, 1.02, 0.5 * kRes);
}

TEST(ProximityTest, BeamsTurnWithYaw) {
  // GIVEN a box whose near face is the plane y = 1.0, i.e. to the vehicle's left at yaw 0
  const auto map = map_of({box({0.0, 1.2, 1.0}, {0.4, 0.4, 0.4})});
  ProximitySensors sensors(*map, kIdeal);
  const Vec3 p(0.01, 0.0, 1.01);
  // THEN at yaw 0 the W (left) beam hits it at 1.0 m and N does not
  auto r = sensors.cast(at(p));
  ASSERT_TRUE(r[kWest].hit);
  EXPECT_NEAR(r[kWest].range_m, 1.0, 1e-6);
  EXPECT_FALSE(r[kNorth].hit);
  // AND at yaw 90 degrees the nose points along +y: N hits at 1.0 m, W (now pointing to -x)
  // and E (to +x) see nothing
  r = sensors.cast(at(p, 0.0, 0.0, 90 * kDeg));
  ASSERT_TRUE(r[kNorth].hit);
  EXPECT_NEAR(r[kNorth].range_m, 1.0, 1e-6);
  EXPECT_LT((r[kNorth].direction - Vec3::UnitY()).norm(), 1e-12);
  EXPECT_FALSE(r[kWest].hit);
  EXPECT_FALSE(r[kEast].hit);
  // AND at yaw 45 degrees the NW beam points along +y and hits at 1.0 m, while N (now towards
  // +x+y) reaches y = 1.0 at x = 1.01, beside the box
  r = sensors.cast(at(p, 0.0, 0.0, 45 * kDeg));
  ASSERT_TRUE(r[kNorthWest].hit);
  EXPECT_NEAR(r[kNorthWest].range_m, 1.0, 1e-6);
  EXPECT_FALSE(r[kNorth].hit);
}

TEST(ProximityTest, RollTiltsTheSideBeamsTowardsTheGround) {
  // GIVEN a vehicle 0.6 m above a ground slab (top face z = 0)
  const auto map = map_of({box({0.0, 0.0, -0.25}, {10.0, 10.0, 0.5})});
  ProximitySensors sensors(*map, kIdeal);
  const Vec3 p(0.01, 0.01, 0.6);
  // THEN level, every beam is horizontal and sees nothing
  auto r = sensors.cast(at(p));
  for (std::size_t b = 0; b < kBeamCount; ++b) expect_no_hit(r[b], 1.5, kBeamNames[b]);
  // AND rolled by +30 degrees (right side down) the E beam points 30 degrees below the horizon
  // and meets the ground after 0.6 / sin(30) = 1.2 m, while the W beam points up and sees nothing
  r = sensors.cast(at(p, 30 * kDeg));
  ASSERT_TRUE(r[kEast].hit);
  EXPECT_NEAR(r[kEast].range_m, 1.2, 1e-6);
  EXPECT_NEAR(r[kEast].hit_point_m.z(), 0.0, 1e-6);
  EXPECT_FALSE(r[kWest].hit);
  EXPECT_FALSE(r[kNorth].hit);  // N stays horizontal under roll
}

TEST(ProximityTest, PitchTurnsAMissOverAShortBoxIntoAHit) {
  // GIVEN a box 0.8 m tall whose near face is x = 1.0, and a vehicle 1.01 m high (above it)
  const auto map = map_of({box({1.2, 0.0, 0.4}, {0.4, 0.4, 0.8})});
  ProximitySensors sensors(*map, kIdeal);
  // THEN level, N passes over the box
  EXPECT_FALSE(sensors.cast(at(kVehicle))[kNorth].hit);
  // AND pitched nose-down by 20 degrees, N descends to z = 1.01 - 1.064 sin(20) = 0.65 at the
  // face: it hits the face after 1.0 / cos(20) = 1.064 m
  const auto down = sensors.cast(at(kVehicle, 0.0, 20 * kDeg));
  ASSERT_TRUE(down[kNorth].hit);
  EXPECT_NEAR(down[kNorth].range_m, 1.0 / std::cos(20 * kDeg), 1e-6);
  // AND S, pointing up and back, sees nothing
  EXPECT_FALSE(down[kSouth].hit);
  // AND pitched nose-up it climbs away and misses again
  EXPECT_FALSE(sensors.cast(at(kVehicle, 0.0, -20 * kDeg))[kNorth].hit);
}

TEST(ProximityTest, AWalkerIsSeenWhereItIsWithItsVelocity) {
  // GIVEN an empty map and a walker crossing ahead: from (1.0, -2.0) to (1.0, 2.0) at 1 m/s
  const auto map = map_of({});
  Walker w;
  w.radius_m = 0.3;
  w.speed_mps = 1.0;
  w.waypoints_m = {{1.0, -2.0}, {1.0, 2.0}};
  ProximitySensors sensors(*map, kIdeal);
  const std::vector<WalkerPath> walkers = {WalkerPath(w)};
  // WHEN the vehicle looks at t = 2 s (the walker on the N beam's line) and at t = 0.5 s, each
  // time with the walkers of that time
  VehicleSample v = at(kVehicle);
  v.time_s = 2.0;
  const auto r = sensors.cast(v, {}, walkers_at(walkers, v.time_s));
  // THEN the N beam meets its cylinder at 1.0 - 0.3 (from the centre, 1 cm off its axis) with the
  // walker's velocity; the beams it does not cross see nothing
  EXPECT_TRUE(r[kNorth].hit);
  EXPECT_NEAR(r[kNorth].range_m, 1.0 - std::sqrt(0.09 - 0.01 * 0.01), 1e-9);
  EXPECT_NEAR(r[kNorth].hit_velocity_mps.y(), 1.0, 1e-12);
  EXPECT_FALSE(r[kSouth].hit);
  EXPECT_EQ(r[kSouth].hit_velocity_mps, math::Vec2::Zero());
  v.time_s = 0.5;  // the walker at y = -1.5: out of the N beam, beyond the range of the others
  EXPECT_FALSE(sensors.cast(v, {}, walkers_at(walkers, v.time_s))[kNorth].hit);
  // AND a nearer voxel hides a walker behind it (the first thing met is what the beam sees)
  const auto wall = map_of({box({0.7, 0.0, 1.0}, {0.1, 1.0, 2.0})});
  ProximitySensors behind(*wall, kIdeal);
  v.time_s = 2.0;
  const auto rb = behind.cast(v, {}, walkers_at(walkers, v.time_s));
  EXPECT_TRUE(rb[kNorth].hit);
  EXPECT_LT(rb[kNorth].range_m, 0.7);
  EXPECT_EQ(rb[kNorth].hit_velocity_mps, math::Vec2::Zero());
}

TEST(ProximityTest, AnotherVehicleIsSeenAsItsSphereWithItsVelocity) {
  // GIVEN an empty map and another vehicle, a sphere of 0.35 m, 1.5 m ahead on the N beam's line
  // (1 cm off it), flying at 0.8 m/s across; and a third out of every beam's range
  const auto map = map_of({});
  ProximitySensors sensors(*map, kIdeal);
  const VehicleSample v = at(kVehicle);
  const std::vector<MovingSphere> others = {
      {v.position_m + Vec3(1.5, 0.01, 0.0), 0.35, math::Vec2(0.0, 0.8)},
      {v.position_m + Vec3(-5.0, 0.0, 0.0), 0.35, math::Vec2(1.0, 0.0)}};
  // WHEN the beams are cast
  const auto r = sensors.cast(v, others);
  // THEN the N beam enters the first sphere where the ray meets it, with its velocity
  ASSERT_TRUE(r[kNorth].hit);
  EXPECT_NEAR(r[kNorth].range_m, 1.5 - std::sqrt(0.35 * 0.35 - 0.01 * 0.01), 1e-9);
  EXPECT_NEAR(r[kNorth].hit_velocity_mps.y(), 0.8, 1e-12);
  // AND no other beam sees anything (the second is beyond the range, behind)
  for (std::size_t b = 0; b < r.size(); ++b) {
    if (b != kNorth) EXPECT_FALSE(r[b].hit) << b;
  }
  // AND without the others the N beam sees nothing: the sphere is what it met
  EXPECT_FALSE(sensors.cast(v)[kNorth].hit);
}

TEST(ProximityTest, ARayMeetsTheNearestSphereAtItsEntry) {
  // GIVEN two spheres on the x axis, at 2 m (r 0.5) and 1 m (r 0.2)
  const std::vector<MovingSphere> s = {{Vec3(2.0, 0.0, 0.0), 0.5, math::Vec2::Zero()},
                                       {Vec3(1.0, 0.0, 0.0), 0.2, math::Vec2::Zero()}};
  // WHEN rays are cast from the origin
  // THEN along +x the nearer one is met at its surface, 0.8 m
  const auto hit = cast_spheres(s, Vec3::Zero(), Vec3::UnitX(), 0.1, 3.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->sphere, 1u);
  EXPECT_NEAR(hit->range_m, 0.8, 1e-12);
  // AND a ray that passes 0.3 m beside both meets only the larger
  const auto side = cast_spheres(s, Vec3(0.0, 0.3, 0.0), Vec3::UnitX(), 0.1, 3.0);
  ASSERT_TRUE(side.has_value());
  EXPECT_EQ(side->sphere, 0u);
  EXPECT_NEAR(side->range_m, 2.0 - 0.4, 1e-12);
  // AND backwards, or with the range ending before them, nothing
  EXPECT_FALSE(cast_spheres(s, Vec3::Zero(), -Vec3::UnitX(), 0.1, 3.0).has_value());
  EXPECT_FALSE(cast_spheres(s, Vec3::Zero(), Vec3::UnitX(), 0.1, 0.7).has_value());
  // AND from inside a sphere it is met at the start of the ray
  const auto inside = cast_spheres(s, Vec3(2.0, 0.0, 0.0), Vec3::UnitY(), 0.35, 3.0);
  ASSERT_TRUE(inside.has_value());
  EXPECT_NEAR(inside->range_m, 0.35, 1e-12);
}

TEST(ProximityTest, AFieldOfViewSeesAThinPostBetweenTwoBeamAxes) {
  // GIVEN a 0.1 m post at bearing -12 degrees, 1.0 m away: off the N axis by more than its
  // half-width (2.9 degrees), inside N's 27 degree cone (its edge ray at -13.5)
  const double a = -12.0 * kDeg;
  const auto map = map_of({box({std::cos(a), 0.01 + std::sin(a), 1.0}, {0.1, 0.1, 2.0})});
  // THEN a single ray per beam misses it, and a 27 degree cone (5 rays) sees it on N, its
  // range along the axis that of the nearest ray
  ProximitySensors ray(*map, kIdeal);
  for (const auto& b : ray.cast(at(kVehicle))) EXPECT_FALSE(b.hit);
  SensorsConfig cone = kIdeal;
  cone.beam_fov_rad = 0.47;
  cone.beam_rays = 5;
  ProximitySensors wide(*map, cone);
  const auto r = wide.cast(at(kVehicle));
  EXPECT_TRUE(r[kNorth].hit);
  for (std::size_t b = kSouth; b < kBeamCount; ++b) EXPECT_FALSE(r[b].hit) << kBeamNames[b];
  EXPECT_GT(r[kNorth].range_m, 0.9);
  EXPECT_LT(r[kNorth].range_m, 1.0);
}

TEST(ProximityTest, NothingBeyondTheRangeIsReported) {
  // GIVEN a face at x = 1.5 m and d0 = 1.5 m
  const auto map = map_of({box({1.7, 0.0, 1.0}, {0.4, 0.4, 0.4})});
  ProximitySensors sensors(*map, kIdeal);
  // THEN from 1 cm in front of the range limit the face is hit at 1.49 m
  auto r = sensors.cast(at({0.01, 0.01, 1.01}));
  ASSERT_TRUE(r[kNorth].hit);
  EXPECT_NEAR(r[kNorth].range_m, 1.49, 1e-6);
  // AND from 1 cm behind it (entry at 1.51 m, though the hit voxel's centre is within the cast's
  // one-voxel margin) nothing is reported: range = range_max, hit point at the end of the beam
  r = sensors.cast(at({-0.01, 0.01, 1.01}));
  expect_no_hit(r[kNorth], 1.5, "N at 1.51 m");
  // AND with a shorter range the same face is out of reach
  SensorsConfig short_range;
  short_range.range_m = 1.0;
  ProximitySensors near(*map, short_range);
  expect_no_hit(near.cast(at(kVehicle))[kNorth], 1.0, "N with d0 = 1 m");
}

TEST(ProximityTest, SelfFilterIgnoresVoxelsInsideTheBody) {
  // GIVEN single voxels on the N beam (the beam runs at y = 0.01, z = 1.01 through the voxel row
  // y 0..0.05, z 1.00..1.05) and a self radius of 0.35 m
  const auto voxel_at = [](double x_from) {
    return box({x_from + 0.5 * kRes, 0.5 * kRes, 1.0 + 0.5 * kRes}, Vec3::Constant(kRes));
  };
  // THEN a voxel from 0.20 to 0.25 m lies inside the body and is not reported
  {
    const auto map = map_of({voxel_at(0.20)});
    ProximitySensors sensors(*map, kIdeal);
    expect_no_hit(sensors.cast(at(kVehicle))[kNorth], 1.5, "voxel at 0.20 m");
    // (without the filter it would be: the filter, not the cast, hides it)
    SensorsConfig unfiltered;
    unfiltered.self_radius_m = 0.0;
    ProximitySensors raw(*map, unfiltered);
    EXPECT_NEAR(raw.cast(at(kVehicle))[kNorth].range_m, 0.20, 1e-6);
  }
  // AND a voxel from 0.40 m, just beyond the body, is reported at its entry
  {
    const auto map = map_of({voxel_at(0.40)});
    ProximitySensors sensors(*map, kIdeal);
    const auto r = sensors.cast(at(kVehicle));
    ASSERT_TRUE(r[kNorth].hit);
    EXPECT_NEAR(r[kNorth].range_m, 0.40, 1e-6);
  }
  // AND an obstacle reaching from inside the body (0.30 m) to beyond it is reported at the hull,
  // 0.35 m: it touches the vehicle
  {
    const auto map = map_of({box({0.5, 0.0, 1.0}, {0.4, 0.4, 0.4})});
    ProximitySensors sensors(*map, kIdeal);
    const auto r = sensors.cast(at(kVehicle));
    ASSERT_TRUE(r[kNorth].hit);
    EXPECT_NEAR(r[kNorth].range_m, 0.35, 1e-9);
  }
  // AND a voxel inside the body does not hide an obstacle behind it
  {
    const auto map = map_of({voxel_at(0.20), kBoxAhead});
    ProximitySensors sensors(*map, kIdeal);
    const auto r = sensors.cast(at(kVehicle));
    ASSERT_TRUE(r[kNorth].hit);
    EXPECT_NEAR(r[kNorth].range_m, 1.0, 1e-6);
  }
}

// A room of four boxes, one 1.0 m from the vehicle on each of N, S, E and W.
std::unique_ptr<octomap::OcTree> room() {
  return map_of({kBoxAhead, box({-1.2, 0.0, 1.0}, {0.4, 0.4, 0.4}),
                 box({0.0, -1.2, 1.0}, {0.4, 0.4, 0.4}), box({0.0, 1.2, 1.0}, {0.4, 0.4, 0.4})});
}

bool same_readings(const std::array<BeamReading, kBeamCount>& a,
                   const std::array<BeamReading, kBeamCount>& b) {
  for (std::size_t i = 0; i < kBeamCount; ++i) {
    if (a[i].hit != b[i].hit || std::memcmp(&a[i].range_m, &b[i].range_m, sizeof(double)) != 0) {
      return false;
    }
  }
  return true;
}

SensorsConfig noisy(std::uint32_t seed, double sigma, double dropout) {
  SensorsConfig c;
  c.noise_seed = seed;
  c.noise_range_sigma_m = sigma;
  c.noise_dropout = dropout;
  return c;
}

TEST(NoiseTest, IdealByDefault) {
  // GIVEN the default configuration
  const auto map = room();
  ProximitySensors sensors(*map, kIdeal);
  // THEN repeated casts give exactly the ideal ranges (no noise unless asked for)
  for (int n = 0; n < 5; ++n) {
    const auto r = sensors.cast(at({0.01, 0.01, 1.01}));
    EXPECT_NEAR(r[kNorth].range_m, 0.99, 1e-6);
    EXPECT_NEAR(r[kSouth].range_m, 1.01, 1e-6);
  }
}

TEST(NoiseTest, SameSeedSameReadingsOtherSeedOthers) {
  // GIVEN three noisy sensors on the same map, two with seed 7 and one with seed 8
  const auto map = room();
  ProximitySensors a(*map, noisy(7, 0.05, 0.2)), b(*map, noisy(7, 0.05, 0.2)),
      c(*map, noisy(8, 0.05, 0.2));
  // WHEN each casts the same sequence of 20 poses
  bool all_same = true, any_differs = false;
  for (int n = 0; n < 20; ++n) {
    const VehicleSample v = at({0.01 * n, 0.01, 1.01}, 0.0, 0.0, 0.05 * n);
    const auto ra = a.cast(v), rb = b.cast(v), rc = c.cast(v);
    all_same = all_same && same_readings(ra, rb);
    any_differs = any_differs || !same_readings(ra, rc);
    // AND every range stays within [0, d0]
    for (const auto& beam : ra) {
      EXPECT_GE(beam.range_m, 0.0);
      EXPECT_LE(beam.range_m, 1.5);
    }
  }
  // THEN the same seed gives bit-identical readings and another seed different ones
  EXPECT_TRUE(all_same);
  EXPECT_TRUE(any_differs);
}

TEST(NoiseTest, DrawsDoNotDependOnWhatWasHit) {
  // GIVEN two sensors with the same seed, the first casting twice in the room, the second first
  // far away (no hits) and then in the room
  const auto map = room();
  ProximitySensors a(*map, noisy(5, 0.05, 0.3)), b(*map, noisy(5, 0.05, 0.3));
  const VehicleSample inside = at({0.01, 0.01, 1.01}), outside = at({50.0, 50.0, 1.0});
  a.cast(inside);
  const auto far = b.cast(outside);
  for (const auto& beam : far) EXPECT_FALSE(beam.hit);
  // THEN their second readings are identical: every call takes the same draws
  EXPECT_TRUE(same_readings(a.cast(inside), b.cast(inside)));
}

TEST(NoiseTest, RangeNoiseHasTheConfiguredSpread) {
  // GIVEN range noise of sigma 5 cm on a beam whose ideal range is 0.99 m
  const auto map = room();
  ProximitySensors sensors(*map, noisy(3, 0.05, 0.0));
  // WHEN it is cast 4000 times
  const int n = 4000;
  double sum = 0.0, sum_sq = 0.0;
  for (int i = 0; i < n; ++i) {
    const double e = sensors.cast(at({0.01, 0.01, 1.01}))[kNorth].range_m - 0.99;
    sum += e;
    sum_sq += e * e;
  }
  const double mean = sum / n, sigma = std::sqrt(sum_sq / n - mean * mean);
  // THEN the error is centred (the standard error of the mean is 0.05 / sqrt(4000) = 0.8 mm;
  // allow 4 of them) with a spread of 5 cm (the standard error of sigma is about 1.1%; allow 5%)
  EXPECT_NEAR(mean, 0.0, 0.0032);
  EXPECT_NEAR(sigma, 0.05, 0.0025);
}

TEST(NoiseTest, DropoutSuppressesHits) {
  const auto map = room();
  const VehicleSample v = at({0.01, 0.01, 1.01});
  // GIVEN dropout 1: THEN no beam ever reports a hit
  ProximitySensors never(*map, noisy(1, 0.0, 1.0));
  for (int i = 0; i < 50; ++i) {
    for (const auto& beam : never.cast(v)) expect_no_hit(beam, 1.5, "dropout 1");
  }
  // GIVEN dropout 0.3: THEN about 70% of the four hitting beams still report (2000 trials: the
  // binomial standard deviation of the share is 1%; allow 4%)
  ProximitySensors some(*map, noisy(1, 0.0, 0.3));
  int hits = 0;
  const int casts = 500;
  for (int i = 0; i < casts; ++i) {
    const auto r = some.cast(v);
    for (std::size_t b = 0; b < kBeamCount; ++b) hits += r[b].hit ? 1 : 0;
  }
  EXPECT_NEAR(hits / (4.0 * casts), 0.7, 0.04);
}

TEST(NoiseTest, WithoutTofTheReadingsAreThoseOfBeforeTheModel) {
  // GIVEN the noisy sensors of the seed test (seed 7, sigma 5 cm, dropout 0.2) in the room, cast
  // from 200 poses turning through the beams' directions
  const auto map = room();
  ProximitySensors noisy_sensors(*map, noisy(7, 0.05, 0.2));
  ProximitySensors ideal(*map, kIdeal);
  int hits = 0;
  double sum = 0.0;
  for (int n = 0; n < 200; ++n) {
    const VehicleSample v = at({0.01 * (n % 20), 0.01, 1.01}, 0.0, 0.0, 0.05 * n);
    const auto r = noisy_sensors.cast(v);
    const auto truth = ideal.cast(v);
    for (std::size_t b = 0; b < kBeamCount; ++b) {
      hits += r[b].hit ? 1 : 0;
      sum += r[b].range_m;
      // THEN each status tells what happened: a hit is valid, a beam whose ideal reading hit but
      // that reports nothing dropped out (a signal fail), and the others saw nothing in range
      const BeamStatus expected = r[b].hit       ? BeamStatus::kValid
                                  : truth[b].hit ? BeamStatus::kSignalFail
                                                 : BeamStatus::kOutOfRange;
      EXPECT_EQ(r[b].status, expected) << n << " " << kBeamNames[b];
      EXPECT_EQ(truth[b].status, truth[b].hit ? BeamStatus::kValid : BeamStatus::kOutOfRange);
    }
  }
  // AND the readings are those the implementation gave before the tof model and the status
  // existed (recorded from it: 312 hits, ranges summing to 2246.5119151239805 m): the same draws
  // in the same order. (A changed draw would move the sum by centimetres; 1e-9 leaves room for
  // another libm's last bits in log and cos.)
  EXPECT_EQ(hits, 312);
  EXPECT_NEAR(sum, 2246.5119151239805, 1e-9);
}

SensorsConfig tof(std::uint32_t seed, double sigma, double dropout) {
  SensorsConfig c = noisy(seed, sigma, dropout);
  c.tof = true;
  return c;
}

// Obstacles at three ranges from kVehicle: N at 0.5 m, E at 1.01 m, S at 1.4 m (d0 = 1.5 m);
// nothing on W or the diagonals.
std::unique_ptr<octomap::OcTree> three_ranges() {
  return map_of({box({0.7, 0.0, 1.0}, {0.4, 0.4, 0.4}), box({0.0, -1.2, 1.0}, {0.4, 0.4, 0.4}),
                 box({-1.6, 0.0, 1.0}, {0.4, 0.4, 0.4})});
}

TEST(TofTest, SignalFailsGrowWithTheSquareOfTheRange) {
  // GIVEN the tof model with dropout 0.5 (at the full range) and no range noise, before
  // obstacles at 0.5, 1.01 and 1.4 m
  const auto map = three_ranges();
  ProximitySensors ideal(*map, kIdeal);
  const auto truth = ideal.cast(at(kVehicle));
  ASSERT_NEAR(truth[kNorth].range_m, 0.5, 1e-6);
  ASSERT_NEAR(truth[kEast].range_m, 1.01, 1e-6);
  ASSERT_NEAR(truth[kSouth].range_m, 1.4, 1e-6);
  ProximitySensors sensors(*map, tof(4, 0.0, 0.5));
  const int casts = 20000;
  std::array<int, kBeamCount> signal_fails{}, valid{};
  for (int i = 0; i < casts; ++i) {
    const auto r = sensors.cast(at(kVehicle));
    for (std::size_t b = 0; b < kBeamCount; ++b) {
      if (!truth[b].hit) {
        // THEN a beam with nothing in range is always out of range
        ASSERT_EQ(r[b].status, BeamStatus::kOutOfRange) << kBeamNames[b];
        ASSERT_FALSE(r[b].hit);
        continue;
      }
      // AND a hitting beam is either valid, at its exact range (no noise), or a signal fail
      // reporting nothing; never a sigma fail without range noise
      ASSERT_NE(r[b].status, BeamStatus::kSigmaFail);
      if (r[b].status == BeamStatus::kValid) {
        ++valid[b];
        ASSERT_TRUE(r[b].hit);
        ASSERT_EQ(r[b].range_m, truth[b].range_m);
      } else {
        ++signal_fails[b];
        ASSERT_EQ(r[b].status, BeamStatus::kSignalFail);
        expect_no_hit(r[b], 1.5, kBeamNames[b]);
      }
    }
  }
  // AND each beam fails at its rate 0.5 (r / 1.5)^2: 5.6% at 0.5 m, 22.7% at 1.01 m, 43.6% at
  // 1.4 m (20000 trials each: binomial standard errors 0.16 to 0.35 points; allow four)
  for (const std::size_t b : {kNorth, kEast, kSouth}) {
    const double share = truth[b].range_m / 1.5;
    const double p = 0.5 * share * share;
    const double rate = static_cast<double>(signal_fails[b]) / casts;
    std::printf("%s at %.2f m: signal fail rate %.4f (expected %.4f)\n", kBeamNames[b],
                truth[b].range_m, rate, p);
    EXPECT_NEAR(rate, p, 4.0 * std::sqrt(p * (1.0 - p) / casts)) << kBeamNames[b];
    EXPECT_EQ(valid[b] + signal_fails[b], casts);
  }
}

TEST(TofTest, NoiseBeyondThreeSigmaIsASigmaFail) {
  // GIVEN the tof model with 5 cm range noise and no dropout, in the room (four beams hitting)
  const auto map = room();
  ProximitySensors ideal(*map, kIdeal);
  const auto truth = ideal.cast(at({0.01, 0.01, 1.01}));
  ProximitySensors sensors(*map, tof(9, 0.05, 0.0));
  const int casts = 40000;
  int trials = 0, sigma_fails = 0;
  double worst = 0.0;
  for (int i = 0; i < casts; ++i) {
    const auto r = sensors.cast(at({0.01, 0.01, 1.01}));
    for (std::size_t b = 0; b < kBeamCount; ++b) {
      if (!truth[b].hit) {
        ASSERT_EQ(r[b].status, BeamStatus::kOutOfRange);
        continue;
      }
      ++trials;
      // THEN a hitting beam is a sigma fail (reporting nothing) or a valid range within 3 sigma
      // of the ideal one; without dropout never a signal fail
      ASSERT_NE(r[b].status, BeamStatus::kSignalFail);
      if (r[b].status == BeamStatus::kSigmaFail) {
        ++sigma_fails;
        expect_no_hit(r[b], 1.5, kBeamNames[b]);
      } else {
        ASSERT_TRUE(r[b].hit);
        worst = std::max(worst, std::abs(r[b].range_m - truth[b].range_m));
      }
    }
  }
  EXPECT_LE(worst, 3.0 * 0.05 + 1e-12);
  EXPECT_GT(worst, 2.5 * 0.05);  // (the gate, not a narrower spread, bounds it)
  // AND sigma fails come at the rate of a normal draw beyond 3 sigma, P(|z| > 3) = 0.270%
  // (160000 trials: 432 expected, Poisson standard deviation 21; allow four)
  const double p = std::erfc(3.0 / std::sqrt(2.0));
  std::printf("sigma fails %d of %d: rate %.5f (expected %.5f)\n", sigma_fails, trials,
              static_cast<double>(sigma_fails) / trials, p);
  EXPECT_NEAR(sigma_fails, p * trials, 4.0 * std::sqrt(p * trials));
}

TEST(TofTest, SignalFailTakesPrecedenceAndTheDrawsAreThoseOfTheDefaultModel) {
  // GIVEN the tof model and the default one with the same seed, noise and dropout, in the room
  const auto map = room();
  ProximitySensors with_tof(*map, tof(21, 0.05, 0.3)), without(*map, noisy(21, 0.05, 0.3));
  int agree = 0, compared = 0;
  for (int i = 0; i < 2000; ++i) {
    const VehicleSample v = at({0.01, 0.01, 1.01});
    const auto a = with_tof.cast(v), b = without.cast(v);
    for (std::size_t k = 0; k < kBeamCount; ++k) {
      // THEN nothing in range is out of range in both
      if (b[k].status == BeamStatus::kOutOfRange) {
        EXPECT_EQ(a[k].status, BeamStatus::kOutOfRange);
        continue;
      }
      ++compared;
      // AND they take the same draws: a tof signal fail (u < p (r / d0)^2) is always a default
      // dropout (u < p), whatever the noise draw says (signal fail first), and a valid tof
      // reading that the default model also kept has the very same noisy range
      if (a[k].status == BeamStatus::kSignalFail) {
        EXPECT_EQ(b[k].status, BeamStatus::kSignalFail);
      }
      if (a[k].status == BeamStatus::kValid && b[k].status == BeamStatus::kValid) {
        EXPECT_EQ(a[k].range_m, b[k].range_m);
        ++agree;
      }
    }
  }
  EXPECT_GT(agree, compared / 3);  // (the comparison did happen)
}

TEST(ProximityConfigTest, InvalidSettingsAreRefused) {
  const auto map = room();
  // GIVEN settings no sensor can have: THEN construction refuses them
  SensorsConfig c;
  c.range_m = 0.0;
  EXPECT_THROW(ProximitySensors(*map, c), std::invalid_argument);
  EXPECT_THROW(ProximitySensors(*map, noisy(1, -0.1, 0.0)), std::invalid_argument);
  EXPECT_THROW(ProximitySensors(*map, noisy(1, 0.0, 1.5)), std::invalid_argument);
  // AND a diverged (non-finite) pose is refused instead of producing beams from nowhere
  ProximitySensors sensors(*map, kIdeal);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(sensors.cast(at({nan, 0.0, 1.0})), std::invalid_argument);
  EXPECT_THROW(sensors.cast(at(kVehicle, 0.0, nan)), std::invalid_argument);
}

}  // namespace
}  // namespace uav::sensors
