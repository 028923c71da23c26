// Unit tests of the camera-like person detector (uav::detector::Camera): detection at the
// configured probability and noise, the field of view, the range limit, the probability's linear
// fall with range, occlusion by the map (exact voxel entry, before and just beyond the person)
// and by walkers (at the measurement time), the Poisson false detections inside the field of
// view, the latency, the frame ticks, determinism and draws independent of what is seen, the
// camera pitch at the follow geometry, body-frame angles of a yawed or pitched vehicle, and the
// constructor's validation.
//
// Statistical bounds: the camera is seeded, so every figure is deterministic; the bounds are
// 4 to 6 standard errors of the estimate, so that a correct model passes for any seed and a
// wrong one (a wrong probability, sigma or mean by more than the bound) fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <vector>

#include "detector/camera.hpp"
#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"
#include "uav/walkers.hpp"
#include "uav/world.hpp"
#include "world_fixtures.hpp"

namespace uav::detector {
namespace {

using math::kPi;
using math::Vec3;
using test::box;

constexpr double kRunRate = 100.0;
constexpr double kStep = 1.0 / kRunRate;
constexpr double kRes = 0.05;

// A detector with a frame at every call, no latency, no false detections and the camera level
// (pitch 0): the person is then straight ahead when it stands ahead at the camera's height.
DetectorConfig level_config() {
  DetectorConfig c;
  c.rate_hz = kRunRate;
  c.latency_s = 0.0;
  c.camera_pitch_rad = 0.0;
  c.false_detections = 0.0;
  return c;
}

// The same, seeing and measuring perfectly (probability 1, no noise).
DetectorConfig ideal_config() {
  DetectorConfig c = level_config();
  c.detection_probability = 1.0;
  c.detection_probability_far = 1.0;
  c.bearing_sigma_rad = 0.0;
  c.range_sigma_per_m = 0.0;
  return c;
}

VehicleSample vehicle_at(std::int64_t tick, const Vec3& position, double yaw = 0.0,
                         double pitch = 0.0, double roll = 0.0) {
  VehicleSample v;
  v.tick = tick;
  v.time_s = static_cast<double>(tick) * kStep;
  v.position_m = position;
  v.euler_rad = Vec3(roll, pitch, yaw);
  return v;
}

TargetSample person_at(std::int64_t tick, const Vec3& ground) {
  TargetSample t;
  t.tick = tick;
  t.time_s = static_cast<double>(tick) * kStep;
  t.position_m = ground;
  return t;
}

// The camera (vehicle) sits off the voxel grid in y and z so that no line of sight runs along a
// voxel face; the person's chest (target_height_m 1.0, the default) is then level with it when
// the ground point has the same y.
const Vec3 kCamera(0.0, 0.013, 1.0 + 0.012);
Vec3 ground_ahead(double x) { return {x, kCamera.y(), 0.012}; }

// One frame of a fresh camera of `config` with the vehicle at `vehicle` and the person's
// ground point at `ground`.
Frame one_frame(const DetectorConfig& config, const VehicleSample& vehicle, const Vec3& ground,
                const octomap::OcTree* map = nullptr, std::vector<WalkerPath> walkers = {}) {
  Camera camera(config, map, kRunRate, kStep);
  auto frame =
      camera.step(vehicle, person_at(vehicle.tick, ground), walkers_at(walkers, vehicle.time_s));
  EXPECT_TRUE(frame.has_value());
  return frame.value_or(Frame{});
}

std::vector<Detection> true_detections(const Frame& f) {
  std::vector<Detection> out;
  for (const Detection& d : f.detections) {
    if (!d.false_alarm) out.push_back(d);
  }
  return out;
}

std::unique_ptr<octomap::OcTree> map_of(std::vector<Obstacle> obstacles) {
  return test::map_of(std::move(obstacles), kRes);
}

std::vector<WalkerPath> standing_walker(double x, double y) {
  Walker w;
  w.radius_m = 0.3;
  w.height_m = 1.8;
  w.speed_mps = 0.0;
  w.waypoints_m = {{x, y}};
  return {WalkerPath(w)};
}

struct Stats {
  double mean = 0.0;
  double sd = 0.0;
};

Stats stats_of(const std::vector<double>& v) {
  Stats s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(s.sd / static_cast<double>(v.size() - 1));
  return s;
}

// The fraction of `frames` frames with the person detected, the person at `range` straight
// ahead; the detections' errors are appended to the vectors when given.
double detection_rate(const DetectorConfig& config, double range, int frames,
                      std::vector<double>* azimuth_error = nullptr,
                      std::vector<double>* elevation_error = nullptr,
                      std::vector<double>* range_error = nullptr) {
  Camera camera(config, nullptr, kRunRate, kStep);
  int detected = 0;
  for (int k = 0; k < frames; ++k) {
    const auto frame = camera.step(vehicle_at(k, kCamera), person_at(k, ground_ahead(range)));
    if (!frame) {
      ADD_FAILURE() << "no frame at tick " << k;
      continue;
    }
    EXPECT_TRUE(frame->visible);
    const auto seen = true_detections(*frame);
    EXPECT_LE(seen.size(), 1u);
    if (seen.empty()) continue;
    ++detected;
    const Detection& d = seen.front();
    EXPECT_EQ(d.sigma_bearing_rad, config.bearing_sigma_rad);
    EXPECT_NEAR(d.sigma_range_m, config.range_sigma_per_m * range, 1e-12);
    if (azimuth_error) azimuth_error->push_back(d.azimuth_rad);
    if (elevation_error) elevation_error->push_back(d.elevation_rad);
    if (range_error) range_error->push_back(d.range_m - range);
  }
  return static_cast<double>(detected) / frames;
}

TEST(DetectorTest, PersonAheadIsDetectedAtTheConfiguredProbabilityAndNoise) {
  // GIVEN the default probabilities (0.98 at 0, 0.6 at 12 m) and noise (0.01 rad, 3 % of the
  // range), the camera level and the person 6 m straight ahead: p = 0.79
  const DetectorConfig config = level_config();
  const double range = 6.0;
  const double p = 0.98 + 0.5 * (0.6 - 0.98);
  std::vector<double> az, el, dr;
  // WHEN 2000 frames are taken
  const int n = 2000;
  const double rate = detection_rate(config, range, n, &az, &el, &dr);
  // THEN the detection rate is p within 4.4 standard errors (sqrt(p (1 - p) / n) = 0.0091)
  EXPECT_NEAR(rate, p, 0.04) << "rate " << rate;
  // AND the angle errors (true angles 0) and the range error have mean 0 and the configured
  // sigmas: the mean within 4 sigma / sqrt(m), the sample sd within 10 % (5 standard errors of
  // a sample sd, 1 / sqrt(2 m) = 1.8 % for m ~ 1600)
  const double sigma_r = 0.03 * range;
  const Stats a = stats_of(az), e = stats_of(el), r = stats_of(dr);
  const double m = static_cast<double>(az.size());
  EXPECT_NEAR(a.mean, 0.0, 4.0 * 0.01 / std::sqrt(m));
  EXPECT_NEAR(e.mean, 0.0, 4.0 * 0.01 / std::sqrt(m));
  EXPECT_NEAR(r.mean, 0.0, 4.0 * sigma_r / std::sqrt(m));
  EXPECT_NEAR(a.sd, 0.01, 0.001) << a.sd;
  EXPECT_NEAR(e.sd, 0.01, 0.001) << e.sd;
  EXPECT_NEAR(r.sd, sigma_r, 0.1 * sigma_r) << r.sd;
  std::printf("p %.4f rate %.4f; az sd %.5f el sd %.5f range sd %.4f (sigma %.3f)\n", p, rate, a.sd,
              e.sd, r.sd, sigma_r);
}

TEST(DetectorTest, ProbabilityFallsLinearlyWithRange) {
  // GIVEN probability 0.9 at zero range and 0.3 at range_m = 12 m
  DetectorConfig config = level_config();
  config.detection_probability = 0.9;
  config.detection_probability_far = 0.3;
  // WHEN 2000 frames are taken at 2 m, 6 m and 11 m
  const int n = 2000;
  for (double range : {2.0, 6.0, 11.0}) {
    const double p = 0.9 + (range / 12.0) * (0.3 - 0.9);
    const double rate = detection_rate(config, range, n);
    // THEN each rate is the linear p(r) within 4.4 standard errors (at most 0.0112)
    EXPECT_NEAR(rate, p, 0.05) << "range " << range << " rate " << rate;
    std::printf("range %.0f m: p %.3f rate %.4f\n", range, p, rate);
  }
}

TEST(DetectorTest, OutsideTheFieldOfViewOrBeyondTheRangeIsNotSeen) {
  // GIVEN an ideal level camera (fov 1.2 x 0.9 rad, range 12 m) and the person at 5 m
  const DetectorConfig config = ideal_config();
  const double r = 5.0;
  struct Case {
    double azimuth, elevation, range;
    bool seen;
  };
  const Case cases[] = {
      {0.0, 0.0, r, true},    {0.59, 0.0, r, true},    {-0.59, 0.0, r, true},
      {0.61, 0.0, r, false},  {-0.61, 0.0, r, false},  {0.0, 0.44, r, true},
      {0.0, -0.44, r, true},  {0.0, 0.46, r, false},   {0.0, -0.46, r, false},
      {0.0, 0.0, 11.9, true}, {0.0, 0.0, 12.1, false}, {3.0, 0.0, r, false},  // behind
  };
  for (const Case& c : cases) {
    const Vec3 chest = kCamera + c.range * Vec3(std::cos(c.elevation) * std::cos(c.azimuth),
                                                std::cos(c.elevation) * std::sin(c.azimuth),
                                                std::sin(c.elevation));
    // WHEN a frame is taken
    const Frame f = one_frame(config, vehicle_at(0, kCamera), chest - Vec3(0, 0, 1.0));
    // THEN the person is seen (and detected: probability 1) exactly inside the limits
    EXPECT_EQ(f.visible, c.seen) << c.azimuth << " " << c.elevation << " " << c.range;
    EXPECT_FALSE(f.occluded);
    EXPECT_EQ(f.detections.size(), c.seen ? 1u : 0u);
    if (c.seen && !f.detections.empty()) {
      EXPECT_NEAR(f.detections[0].azimuth_rad, c.azimuth, 1e-9);
      EXPECT_NEAR(f.detections[0].elevation_rad, c.elevation, 1e-9);
      EXPECT_NEAR(f.detections[0].range_m, c.range, 1e-9);
    }
  }
}

TEST(DetectorTest, AWallBetweenOccludes) {
  // GIVEN an ideal camera and the person 6 m ahead
  const DetectorConfig config = ideal_config();
  const VehicleSample v = vehicle_at(0, kCamera);
  // WHEN a 0.2 m wall stands at x = 3 between them
  auto wall = map_of({box({3.0, 0.0, 1.0}, {0.2, 2.0, 2.0})});
  const Frame blocked = one_frame(config, v, ground_ahead(6.0), wall.get());
  // THEN the person is occluded, not visible, and not detected
  EXPECT_FALSE(blocked.visible);
  EXPECT_TRUE(blocked.occluded);
  EXPECT_TRUE(true_detections(blocked).empty());
  // AND the same wall 2 m to the side, or behind the person, hides nothing
  auto side = map_of({box({3.0, 2.5, 1.0}, {0.2, 2.0, 2.0})});
  auto behind = map_of({box({8.0, 0.0, 1.0}, {0.2, 2.0, 2.0})});
  for (const auto* map : {side.get(), behind.get()}) {
    const Frame f = one_frame(config, v, ground_ahead(6.0), map);
    EXPECT_TRUE(f.visible);
    EXPECT_FALSE(f.occluded);
    EXPECT_EQ(true_detections(f).size(), 1u);
  }
}

TEST(DetectorTest, MapOcclusionUsesTheExactVoxelEntry) {
  // GIVEN an ideal camera and a wall whose first voxel layer is the cube x in [6.00, 6.05]
  // (its face at 6.02: the voxel centre 6.025 is inside the box)
  const DetectorConfig config = ideal_config();
  const VehicleSample v = vehicle_at(0, kCamera);
  auto wall = map_of({box({6.27, 0.0, 1.0}, {0.5, 2.0, 2.0})});
  // WHEN the person stands 2 cm before that voxel (chest at x = 5.98)
  const Frame before = one_frame(config, v, ground_ahead(5.98), wall.get());
  // THEN it is seen: the voxel's centre is within castRay's reach but it begins beyond the person
  EXPECT_TRUE(before.visible);
  EXPECT_FALSE(before.occluded);
  // WHEN it stands 2 cm inside the voxel (x = 6.07: the voxel's centre lies 4.5 cm before it,
  // its entry 7 cm before it; a cast limited to one voxel short of the person would miss it)
  const Frame inside = one_frame(config, v, ground_ahead(6.07), wall.get());
  // THEN it is occluded
  EXPECT_FALSE(inside.visible);
  EXPECT_TRUE(inside.occluded);
  EXPECT_TRUE(inside.detections.empty());
}

TEST(DetectorTest, AWalkerBetweenOccludes) {
  const DetectorConfig config = ideal_config();
  const VehicleSample v = vehicle_at(0, kCamera);
  // GIVEN a walker standing at x = 3 on the line of sight to the person 6 m ahead
  const Frame blocked = one_frame(config, v, ground_ahead(6.0), nullptr, standing_walker(3.0, 0.0));
  // THEN the person is occluded and not detected
  EXPECT_FALSE(blocked.visible);
  EXPECT_TRUE(blocked.occluded);
  EXPECT_TRUE(blocked.detections.empty());
  // AND a walker beyond the person, or 1 m to the side, hides nothing
  for (const Vec3& w : {Vec3(8.0, 0.0, 0.0), Vec3(3.0, 1.0, 0.0)}) {
    const Frame f = one_frame(config, v, ground_ahead(6.0), nullptr, standing_walker(w.x(), w.y()));
    EXPECT_TRUE(f.visible) << w.transpose();
    EXPECT_FALSE(f.occluded) << w.transpose();
    EXPECT_EQ(f.detections.size(), 1u) << w.transpose();
  }
}

TEST(DetectorTest, AWalkerOccludesAtTheMeasurementTime) {
  // GIVEN a latency of 0.5 s and a walker crossing the line of sight at x = 3 at 1 m/s, from
  // y = -3 at t = 0: it is on the line (|y| < 0.3) for t in (2.7, 3.3)
  DetectorConfig config = ideal_config();
  config.latency_s = 0.5;
  Walker w;
  w.speed_mps = 1.0;
  w.waypoints_m = {{3.0, -3.0 + kCamera.y()}, {3.0, 3.0 + kCamera.y()}};
  Camera camera(config, nullptr, kRunRate, kStep);
  const std::vector<WalkerPath> walkers = {WalkerPath(w)};
  // WHEN the camera runs for 4 s with the person 6 m ahead, each step with the walker of its tick
  for (std::int64_t k = 0; k <= 400; ++k) {
    const VehicleSample v = vehicle_at(k, kCamera);
    const auto f = camera.step(v, person_at(k, ground_ahead(6.0)), walkers_at(walkers, v.time_s));
    ASSERT_TRUE(f.has_value());
    const double t = f->measurement_time_s;
    // THEN the person is occluded while the walker was on the line at the measurement time
    // (the frame's time less 0.5 s), not at the frame's time
    if (t > 2.72 && t < 3.28) {
      EXPECT_TRUE(f->occluded) << "tick " << k;
    } else if (t < 2.68 || t > 3.32) {
      EXPECT_TRUE(f->visible) << "tick " << k;
    }
  }
}

TEST(DetectorTest, FalseDetectionsArePoissonInsideTheFieldOfView) {
  // GIVEN 0.5 false detections per frame, the default (pitched) camera and nobody in view
  DetectorConfig config = level_config();
  config.camera_pitch_rad = 0.5;
  config.false_detections = 0.5;
  Camera camera(config, nullptr, kRunRate, kStep);
  const Vec3 vehicle(0.0, 0.0, 1.5);
  const double yaw = 0.8;
  const Vec3 axis(std::cos(0.5), 0.0, -std::sin(0.5));  // the optical axis in the body frame
  const Vec3 left(0.0, 1.0, 0.0);
  const Vec3 up(std::sin(0.5), 0.0, std::cos(0.5));
  std::vector<double> counts;
  double az_min = 1.0, az_max = -1.0, el_min = 1.0, el_max = -1.0, r_max = 0.0;
  // WHEN 4000 frames are taken with the person behind the vehicle
  const int n = 4000;
  for (int k = 0; k < n; ++k) {
    const auto f = camera.step(vehicle_at(k, vehicle, yaw), person_at(k, Vec3(-5.0, -5.0, 0.0)));
    ASSERT_TRUE(f.has_value());
    ASSERT_FALSE(f->visible);
    counts.push_back(static_cast<double>(f->detections.size()));
    for (const Detection& d : f->detections) {
      // THEN each is flagged false and lies in the camera's field of view and range
      EXPECT_TRUE(d.false_alarm);
      const Vec3 body(std::cos(d.elevation_rad) * std::cos(d.azimuth_rad),
                      std::cos(d.elevation_rad) * std::sin(d.azimuth_rad),
                      std::sin(d.elevation_rad));
      const Vec3 cam(body.dot(axis), body.dot(left), body.dot(up));
      const double az = std::atan2(cam.y(), cam.x());
      const double el = std::atan2(cam.z(), std::hypot(cam.x(), cam.y()));
      EXPECT_LE(std::abs(az), 0.6 + 1e-9);
      EXPECT_LE(std::abs(el), 0.45 + 1e-9);
      EXPECT_GT(d.range_m, 0.0);
      EXPECT_LE(d.range_m, 12.0);
      EXPECT_EQ(d.sigma_bearing_rad, config.bearing_sigma_rad);
      EXPECT_NEAR(d.sigma_range_m, config.range_sigma_per_m * d.range_m, 1e-12);
      az_min = std::min(az_min, az);
      az_max = std::max(az_max, az);
      el_min = std::min(el_min, el);
      el_max = std::max(el_max, el);
      r_max = std::max(r_max, d.range_m);
    }
  }
  // AND their number per frame has mean and variance 0.5 (Poisson): the mean within 4.5
  // standard errors (sqrt(0.5 / n) = 0.0112), the variance within 4.4 (sqrt((mu4 - sigma^4) / n)
  // = sqrt(1.0 / n) = 0.0158)
  const Stats s = stats_of(counts);
  EXPECT_NEAR(s.mean, 0.5, 0.05) << s.mean;
  EXPECT_NEAR(s.sd * s.sd, 0.5, 0.07) << s.sd * s.sd;
  // AND they fill the field of view (about 2000 of them: the extremes are near its edges)
  EXPECT_LT(az_min, -0.55);
  EXPECT_GT(az_max, 0.55);
  EXPECT_LT(el_min, -0.4);
  EXPECT_GT(el_max, 0.4);
  EXPECT_GT(r_max, 11.5);
  std::printf("false detections per frame: mean %.4f variance %.4f\n", s.mean, s.sd * s.sd);
}

TEST(DetectorTest, FalseDetectionsDoNotDependOnWhatIsSeen) {
  // GIVEN two cameras of the same seed and 1 false detection per frame, one seeing the person
  // (probability 1), the other with the person behind it
  DetectorConfig config = ideal_config();
  config.false_detections = 1.0;
  config.bearing_sigma_rad = 0.01;
  config.range_sigma_per_m = 0.03;
  Camera seeing(config, nullptr, kRunRate, kStep);
  Camera blind(config, nullptr, kRunRate, kStep);
  int shuffled = 0;
  for (int k = 0; k < 300; ++k) {
    const auto a = seeing.step(vehicle_at(k, kCamera), person_at(k, ground_ahead(5.0)));
    const auto b = blind.step(vehicle_at(k, kCamera), person_at(k, ground_ahead(-5.0)));
    ASSERT_TRUE(a && b);
    ASSERT_TRUE(a->visible);
    ASSERT_FALSE(b->visible);
    // THEN their false detections are the same, frame by frame
    std::vector<double> fa, fb;
    for (const Detection& d : a->detections) {
      if (d.false_alarm) fa.push_back(d.range_m + 100.0 * d.azimuth_rad);
    }
    for (const Detection& d : b->detections) fb.push_back(d.range_m + 100.0 * d.azimuth_rad);
    std::sort(fa.begin(), fa.end());
    std::sort(fb.begin(), fb.end());
    EXPECT_EQ(fa, fb) << "tick " << k;
    if (!a->detections.empty() && a->detections.front().false_alarm) ++shuffled;
  }
  // AND the person is not always first in the list (its place is drawn)
  EXPECT_GT(shuffled, 30);
}

TEST(DetectorTest, LatencyShowsTheWorldEarlier) {
  // GIVEN a latency of 0.05 s (5 steps of 0.01 s), no noise, and the person walking away at
  // 2 m/s from 4 m ahead
  DetectorConfig config = ideal_config();
  config.latency_s = 0.05;
  Camera camera(config, nullptr, kRunRate, kStep);
  const auto person_x = [](double t) { return 4.0 + 2.0 * t; };
  for (std::int64_t k = 0; k < 50; ++k) {
    const double t = static_cast<double>(k) * kStep;
    // WHEN the camera steps with the truth of each tick
    const auto f = camera.step(vehicle_at(k, kCamera), person_at(k, ground_ahead(person_x(t))));
    ASSERT_TRUE(f.has_value());
    ASSERT_EQ(f->detections.size(), 1u);
    // THEN the frame carries its time and shows the world 0.05 s earlier (the first call's
    // while the run is younger), the person where it was then
    const double shown = std::max(0.0, t - 0.05);
    EXPECT_EQ(f->tick, k);
    EXPECT_DOUBLE_EQ(f->time_s, t);
    EXPECT_NEAR(f->measurement_time_s, shown, 1e-12) << "tick " << k;
    EXPECT_NEAR(f->detections[0].range_m, person_x(shown), 1e-9) << "tick " << k;
  }
  // AND a latency is rounded to whole steps: 0.047 s is 5 steps as well
  config.latency_s = 0.047;
  Camera rounded(config, nullptr, kRunRate, kStep);
  std::optional<Frame> last;
  for (std::int64_t k = 0; k <= 20; ++k) {
    last = rounded.step(vehicle_at(k, kCamera), person_at(k, ground_ahead(4.0)));
  }
  ASSERT_TRUE(last.has_value());
  EXPECT_NEAR(last->measurement_time_s, 0.15, 1e-12);
}

TEST(DetectorTest, FramesOnlyOnTheirTicks) {
  // GIVEN a 20 Hz detector in a 100 Hz run
  DetectorConfig config = ideal_config();
  config.rate_hz = 20.0;
  Camera camera(config, nullptr, kRunRate, kStep);
  // WHEN it steps each tick for 1 s
  int frames = 0;
  for (std::int64_t k = 0; k < 100; ++k) {
    const auto f = camera.step(vehicle_at(k, kCamera), person_at(k, ground_ahead(5.0)));
    // THEN a frame comes at the multiples of 5 only, carrying the tick
    EXPECT_EQ(f.has_value(), k % 5 == 0) << "tick " << k;
    if (f) {
      ++frames;
      EXPECT_EQ(f->tick, k);
    }
  }
  EXPECT_EQ(frames, 20);
}

TEST(DetectorTest, SameSeedSameFrames) {
  // GIVEN the default noise and 0.3 false detections per frame
  DetectorConfig config = level_config();
  config.false_detections = 0.3;
  const auto run = [&](std::uint32_t seed) {
    DetectorConfig c = config;
    c.seed = seed;
    Camera camera(c, nullptr, kRunRate, kStep);
    std::vector<double> out;
    for (std::int64_t k = 0; k < 200; ++k) {
      const auto f = camera.step(vehicle_at(k, kCamera), person_at(k, ground_ahead(7.0)));
      for (const Detection& d : f->detections) {
        out.insert(out.end(), {static_cast<double>(k), d.azimuth_rad, d.elevation_rad, d.range_m,
                               d.false_alarm ? 1.0 : 0.0});
      }
    }
    return out;
  };
  // THEN two runs of one seed give the same detections, another seed others
  const auto a = run(7), b = run(7), c = run(8);
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(DetectorTest, PitchedCameraSeesThePersonAtTheFollowGeometry) {
  // GIVEN the default detector (camera pitched 0.5 rad down, fov 1.2 x 0.9 rad) on a vehicle
  // 1.5 m above the ground and 1.2 m behind the person, facing it: the chest (1.0 m) is 0.395 rad
  // below the body x axis, 0.105 rad above the optical axis
  DetectorConfig config;
  config.rate_hz = kRunRate;
  config.detection_probability = 1.0;
  config.detection_probability_far = 1.0;
  config.bearing_sigma_rad = 0.0;
  config.range_sigma_per_m = 0.0;
  config.false_detections = 0.0;
  const VehicleSample v = vehicle_at(0, Vec3(0.0, 0.0, 1.5), 0.0);
  const Vec3 ground(1.2, 0.0, 0.0);
  // WHEN a frame is taken (the latency is of no concern: the scene stands still)
  const Frame f = one_frame(config, v, ground);
  // THEN the person is in view, reported in the body frame
  EXPECT_TRUE(f.visible);
  ASSERT_EQ(f.detections.size(), 1u);
  EXPECT_NEAR(f.detections[0].azimuth_rad, 0.0, 1e-12);
  EXPECT_NEAR(f.detections[0].elevation_rad, -std::atan2(0.5, 1.2), 1e-12);
  EXPECT_NEAR(f.detections[0].range_m, 1.3, 1e-12);
  // AND the feet (target height 0, 0.896 rad below the body x axis) are in view of the pitched
  // camera but not of a level one, nor of one pitched up
  config.target_height_m = 0.0;
  EXPECT_TRUE(one_frame(config, v, ground).visible);
  config.camera_pitch_rad = 0.0;
  EXPECT_FALSE(one_frame(config, v, ground).visible);
  config.target_height_m = 1.0;
  config.camera_pitch_rad = -0.5;
  EXPECT_FALSE(one_frame(config, v, ground).visible);
}

TEST(DetectorTest, AnglesAreInTheBodyFrame) {
  const DetectorConfig config = ideal_config();
  // GIVEN a vehicle yawed 1.0 rad
  const double yaw = 1.0;
  for (double bearing : {0.3, -0.3}) {
    // WHEN the person stands 5 m away at world heading yaw + bearing, level with the camera
    const Vec3 chest = kCamera + 5.0 * Vec3(std::cos(yaw + bearing), std::sin(yaw + bearing), 0.0);
    const Frame f = one_frame(config, vehicle_at(0, kCamera, yaw), chest - Vec3(0, 0, 1.0));
    // THEN its azimuth is the bearing from the body x axis, left positive
    ASSERT_EQ(f.detections.size(), 1u);
    EXPECT_NEAR(f.detections[0].azimuth_rad, bearing, 1e-12);
    EXPECT_NEAR(f.detections[0].elevation_rad, 0.0, 1e-12);
  }
  // AND a vehicle pitched 0.2 rad nose down (positive ZYX pitch) sees a level person ahead
  // 0.2 rad above its body x-y plane
  const Frame pitched = one_frame(config, vehicle_at(0, kCamera, 0.0, 0.2), ground_ahead(5.0));
  ASSERT_EQ(pitched.detections.size(), 1u);
  EXPECT_NEAR(pitched.detections[0].elevation_rad, 0.2, 1e-12);
  // AND the camera pitch turns only the field of view, not the reported angles: a person on the
  // optical axis of a camera pitched 0.3 rad down has body elevation -0.3
  DetectorConfig down = config;
  down.camera_pitch_rad = 0.3;
  const Vec3 chest = kCamera + 5.0 * Vec3(std::cos(0.3), 0.0, -std::sin(0.3));
  const Frame on_axis = one_frame(down, vehicle_at(0, kCamera), chest - Vec3(0, 0, 1.0));
  ASSERT_EQ(on_axis.detections.size(), 1u);
  EXPECT_NEAR(on_axis.detections[0].elevation_rad, -0.3, 1e-12);
  // AND off the axis too: body azimuth 0.4 and elevation -0.3 (camera azimuth 0.38) are reported
  // as such
  const Vec3 off = kCamera + 5.0 * Vec3(std::cos(0.3) * std::cos(0.4),
                                        std::cos(0.3) * std::sin(0.4), -std::sin(0.3));
  const Frame off_axis = one_frame(down, vehicle_at(0, kCamera), off - Vec3(0, 0, 1.0));
  ASSERT_EQ(off_axis.detections.size(), 1u);
  EXPECT_NEAR(off_axis.detections[0].azimuth_rad, 0.4, 1e-12);
  EXPECT_NEAR(off_axis.detections[0].elevation_rad, -0.3, 1e-12);
}

TEST(DetectorTest, ValidationErrors) {
  const auto make = [](const DetectorConfig& c, double run_rate = kRunRate, double step = kStep) {
    Camera camera(c, nullptr, run_rate, step);
  };
  EXPECT_NO_THROW(make(DetectorConfig{}));
  const auto bad = [&](auto edit) {
    DetectorConfig c;
    edit(c);
    EXPECT_THROW(make(c), std::invalid_argument);
  };
  bad([](DetectorConfig& c) { c.rate_hz = 30.0; });  // 100 / 30 is not whole
  bad([](DetectorConfig& c) { c.rate_hz = 0.0; });
  bad([](DetectorConfig& c) { c.rate_hz = 200.0; });
  bad([](DetectorConfig& c) { c.fov_horizontal_rad = 0.0; });
  bad([](DetectorConfig& c) { c.fov_horizontal_rad = kPi; });
  bad([](DetectorConfig& c) { c.fov_vertical_rad = -0.1; });
  bad([](DetectorConfig& c) { c.fov_vertical_rad = 3.5; });
  bad([](DetectorConfig& c) { c.detection_probability = 1.1; });
  bad([](DetectorConfig& c) { c.detection_probability = -0.1; });
  bad([](DetectorConfig& c) { c.detection_probability_far = 1.5; });
  bad([](DetectorConfig& c) { c.detection_probability_far = std::nan(""); });
  bad([](DetectorConfig& c) { c.bearing_sigma_rad = -0.01; });
  bad([](DetectorConfig& c) { c.range_sigma_per_m = -0.01; });
  bad([](DetectorConfig& c) { c.false_detections = -1.0; });
  bad([](DetectorConfig& c) { c.latency_s = -0.01; });
  bad([](DetectorConfig& c) { c.range_m = 0.0; });
  DetectorConfig ok;
  EXPECT_THROW(make(ok, 0.0), std::invalid_argument);
  EXPECT_THROW(make(ok, kRunRate, 0.0), std::invalid_argument);
  ok.rate_hz = 25.0;
  EXPECT_NO_THROW(make(ok));
}

}  // namespace
}  // namespace uav::detector
