// The target tracker against a truth of our own: a person walking a path (straight at 0.8 m/s,
// then a quarter turn, then straight on) or moving exactly as the filter's model says (white
// acceleration of the configured PSD), and a vehicle 1.2 m behind and 1.5 m above, yawed toward
// the person and rocking a little in roll and pitch. Its detections are computed exactly from
// the geometry (the inverse of the tracker's detection-to-world map) plus seeded Gaussian noise
// (std::mt19937 and our own Box-Muller, so every figure is the same with any standard library),
// at 20 Hz with 0.05 s latency, detection probability 0.9 and false detections in a box around
// the person. Poses come at 100 Hz.
#include "tracker/tracker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace uav::tracker {
namespace {

using math::Mat3;
using math::Vec2;
using math::Vec3;

constexpr double kPoseDt = 0.01;  // 100 Hz poses
constexpr int kFramePeriod = 5;   // 20 Hz frames
constexpr int kLatencyTicks = 5;  // 0.05 s
constexpr double kLatencyS = 0.05;
constexpr double kBearingSigma = 0.01;    // [rad]
constexpr double kRangeSigmaPerM = 0.03;  // [-]
constexpr double kChestHeight = 1.0;      // [m] the point of the person the camera sees
constexpr double kFollowDistance = 1.2;   // [m] behind
constexpr double kFollowHeight = 1.5;     // [m] above the ground
constexpr double kWalkSpeed = 0.8;        // [m/s]
constexpr double kTurnStart = 8.0;        // [s] straight until then
constexpr double kTurnRate = 0.5;         // [rad/s] left, for a quarter turn

class Random {
 public:
  explicit Random(std::uint32_t seed) : generator_(seed) {}
  // Uniform in (0, 1): never 0, whose log is infinite.
  double uniform() { return (static_cast<double>(generator_()) + 0.5) / 4294967296.0; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double normal() {
    const double u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * math::kPi * u2);
  }

 private:
  std::mt19937 generator_;
};

// Two-sided chi-square quantile by Wilson-Hilferty: k (1 - 2/(9k) + z sqrt(2/(9k)))^3.
double chi_square_quantile(double dof, double z) {
  const double a = 2.0 / (9.0 * dof);
  return dof * std::pow(1.0 - a + z * std::sqrt(a), 3);
}
constexpr double kZ975 = 1.959963985;

struct PersonState {
  Vec2 position = Vec2::Zero();
  Vec2 velocity = Vec2::Zero();
};

// The walk: straight along +x at 0.8 m/s until kTurnStart, a left quarter turn at kTurnRate,
// then straight along +y.
PersonState walk(double t) {
  const double radius = kWalkSpeed / kTurnRate;
  const double turn_end = kTurnStart + 0.5 * math::kPi / kTurnRate;
  const Vec2 corner(kWalkSpeed * kTurnStart, 0.0);
  PersonState s;
  if (t <= kTurnStart) {
    s.position = Vec2(kWalkSpeed * t, 0.0);
    s.velocity = Vec2(kWalkSpeed, 0.0);
  } else if (t <= turn_end) {
    const double angle = kTurnRate * (t - kTurnStart);
    s.position = corner + radius * Vec2(std::sin(angle), 1.0 - std::cos(angle));
    s.velocity = kWalkSpeed * Vec2(std::cos(angle), std::sin(angle));
  } else {
    s.position = corner + Vec2(radius, radius + kWalkSpeed * (t - turn_end));
    s.velocity = Vec2(0.0, kWalkSpeed);
  }
  return s;
}

// The vehicle: kFollowDistance behind along `heading`, kFollowHeight up, yawed to `heading`,
// rocking in roll and pitch.
VehicleSample vehicle_at(std::int64_t tick, const Vec2& person, double heading) {
  VehicleSample v;
  v.tick = tick;
  v.time_s = static_cast<double>(tick) * kPoseDt;
  const Vec2 behind = person - kFollowDistance * Vec2(std::cos(heading), std::sin(heading));
  v.position_m = Vec3(behind.x(), behind.y(), kFollowHeight);
  v.euler_rad = Vec3(0.05 * std::sin(2.1 * v.time_s), 0.08 * std::sin(1.3 * v.time_s), heading);
  return v;
}

// The exact detection of a world point from a pose (the inverse of the tracker's map).
DetectionIn detect(const VehicleSample& pose, const Vec3& point) {
  const Vec3 b = math::world_to_body(pose.euler_rad, point - pose.position_m);
  DetectionIn d;
  d.azimuth_rad = std::atan2(b.y(), b.x());
  d.elevation_rad = std::atan2(b.z(), std::hypot(b.x(), b.y()));
  d.range_m = b.norm();
  d.sigma_bearing_rad = kBearingSigma;
  d.sigma_range_m = kRangeSigmaPerM * d.range_m;
  return d;
}

// The world ground point of a detection from a pose (the tracker's map, written out here).
Vec2 ground_point(const VehicleSample& pose, const DetectionIn& d) {
  const Vec3 direction(std::cos(d.elevation_rad) * std::cos(d.azimuth_rad),
                       std::cos(d.elevation_rad) * std::sin(d.azimuth_rad),
                       std::sin(d.elevation_rad));
  return (pose.position_m + math::body_to_world(pose.euler_rad, d.range_m * direction)).head<2>();
}

Vec3 chest(const Vec2& ground) { return Vec3(ground.x(), ground.y(), kChestHeight); }

enum class Path { kWalk, kModel };

struct SimOptions {
  Path path = Path::kWalk;
  std::uint32_t seed = 1;
  double duration_s = 16.0;
  double detection_probability = 0.9;
  double false_probability = 0.05;  // a false detection in a frame (after clutter_start_s)
  double clutter_start_s = 1.0;     // none before: the first detection starts the track
  double false_box_m = 3.0;         // half-width of the box around the person
  double occlusion_from_s = -1.0;   // measurement times in [from, to) miss the person
  double occlusion_to_s = -1.0;
  TrackerConfig config;
};

struct Sample {
  double time_s = 0.0;
  Track track;
  PersonState truth;
};

struct SimResult {
  std::vector<Sample> samples;           // estimate() at every pose tick, after that tick's frame
  std::vector<double> raw_error_m;       // horizontal error of every true detection
  std::vector<double> filtered_error_m;  // estimate(tm) after each frame, from 2 s on
  std::vector<double> filtered_velocity_error_mps;
  std::vector<double> velocity_sigma_mps;  // sqrt(trace P_vv) there
  // From 2 s on, at every tick: the newest raw detection's point against the truth of the tick
  // (what one would have without a tracker).
  std::vector<double> latest_detection_error_m;
  std::uint64_t false_made = 0;
  std::vector<double> reacquired_s;  // measurement times of frames that ended a lost spell
};

SimResult simulate(const SimOptions& o) {
  const auto ticks = static_cast<std::int64_t>(std::llround(o.duration_s / kPoseDt));
  // The truth on the pose grid.
  std::vector<PersonState> truth(static_cast<std::size_t>(ticks + 1));
  std::vector<double> heading(truth.size(), 0.0);
  if (o.path == Path::kWalk) {
    for (std::size_t k = 0; k < truth.size(); ++k) {
      truth[k] = walk(static_cast<double>(k) * kPoseDt);
      heading[k] = std::atan2(truth[k].velocity.y(), truth[k].velocity.x());
    }
  } else {
    // The filter's own model sampled exactly: per axis (p, v) += F, w ~ N(0, q Q(dt)) by its
    // Cholesky factor; the initial velocity from the filter's prior N(0, sigma_v^2). The vehicle
    // keeps a fixed offset and yaw (the person's heading means nothing when it stops).
    Random model(o.seed * 7919u + 17u);
    const double q = o.config.acceleration_psd, dt = kPoseDt;
    const double a = std::sqrt(q * dt * dt * dt / 3.0);
    const double b = q * dt * dt / 2.0 / a;
    const double c = std::sqrt(q * dt - b * b);
    truth[0].velocity = o.config.initial_velocity_sigma_mps * Vec2(model.normal(), model.normal());
    for (std::size_t k = 1; k < truth.size(); ++k) {
      PersonState s = truth[k - 1];
      for (int axis = 0; axis < 2; ++axis) {
        const double n1 = model.normal(), n2 = model.normal();
        s.position[axis] += dt * s.velocity[axis] + a * n1;
        s.velocity[axis] += b * n1 + c * n2;
      }
      truth[k] = s;
    }
  }
  std::vector<VehicleSample> poses(truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k) {
    poses[k] = vehicle_at(static_cast<std::int64_t>(k), truth[k].position, heading[k]);
  }

  // Separate streams: the person's detections do not change with the clutter.
  Random noise(o.seed);
  Random clutter(o.seed + 1000003u);
  Tracker tracker(o.config);
  SimResult result;
  bool was_lost = true;
  bool have_detection = false;
  Vec2 latest_detection = Vec2::Zero();
  for (std::int64_t k = 0; k <= ticks; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    tracker.add_pose(poses[ku]);
    const double t = poses[ku].time_s;
    if (k >= kLatencyTicks && k % kFramePeriod == 0) {
      const double tm = t - kLatencyS;  // not exactly a pose's time: the 1e-9 tolerance
      const std::size_t km = ku - kLatencyTicks;
      const VehicleSample& pose = poses[km];
      std::vector<DetectionIn> frame;
      // Draws per frame in a fixed order whatever is seen.
      const bool seen = noise.uniform() < o.detection_probability;
      const double n_az = noise.normal(), n_el = noise.normal(), n_r = noise.normal();
      const bool occluded = tm >= o.occlusion_from_s - 1e-9 && tm < o.occlusion_to_s - 1e-9;
      if (seen && !occluded) {
        DetectionIn d = detect(pose, chest(truth[km].position));
        d.azimuth_rad += kBearingSigma * n_az;
        d.elevation_rad += kBearingSigma * n_el;
        d.range_m += d.sigma_range_m * n_r;
        frame.push_back(d);
        result.raw_error_m.push_back((ground_point(pose, d) - truth[km].position).norm());
        latest_detection = ground_point(pose, d);
        have_detection = true;
      }
      const bool false_one = clutter.uniform() < o.false_probability;
      const double fx = clutter.uniform(-o.false_box_m, o.false_box_m);
      const double fy = clutter.uniform(-o.false_box_m, o.false_box_m);
      const double fz = clutter.uniform(0.0, 2.0);
      const bool first = clutter.uniform() < 0.5;
      if (false_one && tm >= o.clutter_start_s) {
        const Vec3 point(truth[km].position.x() + fx, truth[km].position.y() + fy, fz);
        const DetectionIn d = detect(pose, point);
        frame.insert(first ? frame.begin() : frame.end(), d);
        ++result.false_made;
      }
      tracker.update(tm, frame);
      const Track after = tracker.estimate(tm);
      if (tm >= 2.0) {
        result.filtered_error_m.push_back((after.position_m - truth[km].position).norm());
        result.filtered_velocity_error_mps.push_back(
            (after.velocity_mps - truth[km].velocity).norm());
        result.velocity_sigma_mps.push_back(
            std::sqrt(after.covariance.bottomRightCorner<2, 2>().trace()));
      }
      if (was_lost && !after.lost && after.initialised) result.reacquired_s.push_back(tm);
      was_lost = after.lost;
    }
    result.samples.push_back({t, tracker.estimate(t), truth[ku]});
    if (t >= 2.0 && have_detection) {
      result.latest_detection_error_m.push_back((latest_detection - truth[ku].position).norm());
    }
  }
  return result;
}

double position_error(const Sample& s) { return (s.track.position_m - s.truth.position).norm(); }
double nees(const Sample& s) {
  const Vec2 e = s.track.position_m - s.truth.position;
  const Eigen::Matrix2d p = s.track.covariance.topLeftCorner<2, 2>();
  return e.dot(p.inverse() * e);
}
const Sample& at(const SimResult& r, double t) {
  const auto k = static_cast<std::size_t>(std::llround(t / kPoseDt));
  return r.samples.at(k);
}
double rms(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x * x;
  return std::sqrt(sum / static_cast<double>(v.size()));
}

// (1) Accuracy on the walk over 20 seeds, from 2 s on (the turn's 0.4 m/s^2 included), with the
// default configuration. The raw detection error is about 0.04 m RMS (range noise 3 % of 1.3 m,
// nearly horizontal). Bounds, each with a margin over the figures printed:
// - at the measurement time, right after each frame, against the raw detection of the same
//   time: the default PSD (0.5 m^2/s^3) against noise this small is a fast filter (tracking
//   index sqrt(q dt^3) / sigma ~ 0.2, position gain ~ 0.5), so it averages only a few frames:
//   below 0.8 of the raw error;
// - at every tick (what the controller gets), against the newest raw detection taken as the
//   person's position (0.05 s to 0.1 s old, 4 to 8 cm of walk behind): below 0.6 of it;
// - velocity: below the filter's own claimed sigma (a walk has far less acceleration than the
//   model's PSD, so the filter must be conservative) and below 0.25 m/s;
// - NEES of position at 1 s spacing: conservative, never overconfident: its mean below the 95 %
//   upper chi-square bound.
TEST(Tracker, TracksAWalkBetterThanTheRawDetections) {
  std::vector<double> raw, filtered, latest, position, velocity, velocity_sigma;
  double nees_sum = 0.0;
  int nees_count = 0;
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    SimOptions o;
    o.seed = seed;
    const SimResult r = simulate(o);
    raw.insert(raw.end(), r.raw_error_m.begin(), r.raw_error_m.end());
    filtered.insert(filtered.end(), r.filtered_error_m.begin(), r.filtered_error_m.end());
    latest.insert(latest.end(), r.latest_detection_error_m.begin(),
                  r.latest_detection_error_m.end());
    velocity.insert(velocity.end(), r.filtered_velocity_error_mps.begin(),
                    r.filtered_velocity_error_mps.end());
    velocity_sigma.insert(velocity_sigma.end(), r.velocity_sigma_mps.begin(),
                          r.velocity_sigma_mps.end());
    for (const Sample& s : r.samples) {
      if (s.time_s < 2.0) continue;
      ASSERT_TRUE(s.track.initialised);
      ASSERT_FALSE(s.track.lost) << s.time_s;
      position.push_back(position_error(s));
      if (std::fmod(s.time_s + 1e-9, 1.0) < 1e-6) {
        nees_sum += nees(s);
        ++nees_count;
      }
    }
  }
  const double max_error = *std::max_element(position.begin(), position.end());
  const double mean_nees = nees_sum / nees_count;
  const double upper = chi_square_quantile(2.0 * nees_count, kZ975) / nees_count;
  std::cout << "walk: raw detection RMS " << rms(raw) << " m, filtered " << rms(filtered)
            << " m; at every tick: track " << rms(position) << " m (max " << max_error
            << ") vs newest detection " << rms(latest) << " m; velocity RMS " << rms(velocity)
            << " m/s (claimed sigma " << rms(velocity_sigma) << "); mean NEES " << mean_nees
            << " (upper 95 % " << upper << ", " << nees_count << " samples)\n";
  EXPECT_GT(rms(raw), 0.03);  // the noise is really there
  EXPECT_LT(rms(filtered), 0.8 * rms(raw));
  EXPECT_LT(rms(position), 0.6 * rms(latest));
  EXPECT_LT(max_error, 0.2);
  EXPECT_LT(rms(velocity), rms(velocity_sigma));
  EXPECT_LT(rms(velocity), 0.25);
  EXPECT_LT(mean_nees, upper);
}

// (2) Consistency on the model's own truth (white acceleration of the configured PSD, initial
// velocity from the prior, no clutter): the position NEES at t = 10 s of 1000 independent runs.
// If the filter is consistent their sum is chi-square with 2000 degrees of freedom, so the mean
// lies within the two-sided 95 % bounds chi2(2000, 0.025 / 0.975) / 1000 ~ [1.88, 2.13]. One
// sample per run: the samples are independent, and the bound is exact up to the linearisation
// of the detection map (bearing error 0.013 m at 1.3 m: second-order terms ~ 1e-4 m). The gate
// is opened for this: a gate truncates exactly the innovations that would correct a large
// error, and a rejection leaves the next innovation large too, so with the default 99 % gate
// about 2.4 % of the true detections are rejected (not 1 %) and the mean NEES is ~2.2 (printed,
// not asserted; a 99.9 % gate, 13.8, gives 0.2 % and ~2.02).
TEST(Tracker, PositionNeesIsChiSquareOnTheModelsOwnTruth) {
  constexpr int kRuns = 1000;
  const auto mean_nees = [](double gate, double t) {
    double sum = 0.0;
    for (int run = 0; run < kRuns; ++run) {
      SimOptions o;
      o.path = Path::kModel;
      o.seed = 100u + static_cast<std::uint32_t>(run);
      o.duration_s = t;
      o.false_probability = 0.0;
      o.config.gate = gate;
      sum += nees(simulate(o).samples.back());
    }
    return sum / kRuns;
  };
  const double open = mean_nees(1e9, 10.0);
  const double lower = chi_square_quantile(2.0 * kRuns, -kZ975) / kRuns;
  const double upper = chi_square_quantile(2.0 * kRuns, kZ975) / kRuns;
  std::cout << "model truth: mean position NEES at 10 s " << open << ", 95 % bounds [" << lower
            << ", " << upper << "]; with the default gate " << mean_nees(TrackerConfig{}.gate, 10.0)
            << "\n";
  EXPECT_GT(open, lower);
  EXPECT_LT(open, upper);
}

// (3) False detections, half the frames one, anywhere in a 6 m box around the person (in front
// of or behind the true one in the frame): the gate rejects nearly all of them (a 99 % gate of
// ~0.1 m against a 36 m^2 box: well under 1 % land inside it) and the track is the clean run's
// (same person detections: separate random streams).
TEST(Tracker, GateRejectsFalseDetections) {
  SimOptions o;
  o.seed = 3;
  o.false_probability = 0.0;
  const SimResult clean = simulate(o);
  o.false_probability = 0.5;
  const SimResult cluttered = simulate(o);
  ASSERT_GT(cluttered.false_made, 100u);
  const Track last = cluttered.samples.back().track;
  std::vector<double> clean_error, cluttered_error;
  double worst_difference = 0.0;
  for (std::size_t i = 0; i < clean.samples.size(); ++i) {
    if (clean.samples[i].time_s < 2.0) continue;
    clean_error.push_back(position_error(clean.samples[i]));
    cluttered_error.push_back(position_error(cluttered.samples[i]));
    ASSERT_FALSE(cluttered.samples[i].track.lost);
    worst_difference = std::max(
        worst_difference,
        (clean.samples[i].track.position_m - cluttered.samples[i].track.position_m).norm());
  }
  std::cout << "clutter: " << cluttered.false_made << " false made, " << last.rejected
            << " rejected, " << last.accepted << " accepted (clean "
            << clean.samples.back().track.accepted << "), RMS " << rms(cluttered_error)
            << " m vs clean " << rms(clean_error) << " m, worst difference " << worst_difference
            << " m\n";
  EXPECT_GT(last.rejected, 0u);
  // Nearly every false one rejected (a true detection beyond the 99 % gate is rejected too).
  EXPECT_GE(static_cast<double>(last.rejected), 0.97 * static_cast<double>(cluttered.false_made));
  EXPECT_LT(rms(cluttered_error), 1.1 * rms(clean_error));
  EXPECT_LT(worst_difference, 0.1);
  // Every detection is counted once, accepted or rejected.
  EXPECT_EQ(last.accepted + last.rejected, cluttered.raw_error_m.size() + cluttered.false_made);
}

// (4) Occlusion of 1.5 s on the straight walk (every frame seen otherwise, no clutter): not lost
// for lost_timeout_s after the last detection, lost after; the covariance grows all along; the
// prediction walks on with the person (after 1 s the error is the velocity error times 1 s plus
// the last position error: < 0.3 m). The first detection after it restarts the track (within
// 3 m of the prediction), at that detection, velocity zero, and the error is small again within
// 0.5 s (velocity prior 1 m/s: a few frames learn 0.8 m/s).
TEST(Tracker, LostWhileOccludedThenReacquired) {
  SimOptions o;
  o.seed = 4;
  o.detection_probability = 1.0;
  o.false_probability = 0.0;
  o.occlusion_from_s = 4.0;
  o.occlusion_to_s = 5.5;
  o.duration_s = 8.0;
  const SimResult r = simulate(o);
  const double last_seen = 3.95;  // measurement time of the last frame before the occlusion
  EXPECT_NEAR(at(r, 4.0).track.last_detection_s, last_seen, 1e-9);
  EXPECT_FALSE(at(r, last_seen + 0.95).track.lost);
  EXPECT_TRUE(at(r, last_seen + 1.05).track.lost);
  double previous_trace = 0.0;
  for (double t = 4.0; t < 5.55 - 1e-9; t += 0.01) {
    const double trace = at(r, t).track.covariance.topLeftCorner<2, 2>().trace();
    EXPECT_GT(trace, previous_trace) << t;
    previous_trace = trace;
  }
  const Sample& one_second = at(r, last_seen + 1.0);
  const double before = at(r, 3.95).track.covariance.topLeftCorner<2, 2>().trace();
  const double after_one_second = one_second.track.covariance.topLeftCorner<2, 2>().trace();
  std::cout << "occlusion: error after 1 s " << position_error(one_second) << " m, position "
            << "sigma " << std::sqrt(before / 2) << " -> " << std::sqrt(after_one_second / 2)
            << " m, error at the end (1.6 s) " << position_error(at(r, 5.55)) << " m\n";
  EXPECT_LT(position_error(one_second), 0.3);
  EXPECT_GT(after_one_second, 10.0 * before);

  // Reacquired at the first frame after the occlusion, measurement 5.5, delivered at 5.55.
  ASSERT_EQ(r.reacquired_s.size(), 2u);  // the start and after the occlusion
  EXPECT_NEAR(r.reacquired_s[1], 5.5, 1e-9);
  EXPECT_TRUE(at(r, 5.54).track.lost);
  const Track restarted = at(r, 5.55).track;
  EXPECT_FALSE(restarted.lost);
  EXPECT_NEAR(restarted.last_detection_s, 5.5, 1e-9);
  // Restarted, not updated: velocity zero at the detection's time, velocity sigma the prior.
  EXPECT_NEAR(restarted.velocity_mps.norm(), 0.0, 1e-12);
  EXPECT_NEAR(restarted.covariance(2, 2), 1.0 + o.config.acceleration_psd * 0.05, 1e-12);
  const double recovered = position_error(at(r, 6.0));
  std::cout << "reacquired: error at the restart " << position_error(at(r, 5.55))
            << " m, 0.5 s later " << recovered << " m, 1 s later " << position_error(at(r, 6.5))
            << " m\n";
  EXPECT_LT(recovered, 0.15);
  EXPECT_LT(position_error(at(r, 6.5)), 0.1);
}

// A vehicle standing at the origin looking along +x, and a person walking along +x at 0.8 m/s
// from x = 2 m, seen without noise every 0.05 s for 3 s.
VehicleSample still_vehicle(double t) {
  VehicleSample v;
  v.time_s = t;
  v.position_m = Vec3(0.0, 0.0, kFollowHeight);
  return v;
}
void feed_straight_walk(Tracker& tracker, double until_s) {
  for (int k = 0; k * 0.05 <= until_s + 1e-9; ++k) {
    const double t = k * 0.05;
    tracker.add_pose(still_vehicle(t));
    tracker.update(t, {detect(still_vehicle(t), chest(Vec2(2.0 + kWalkSpeed * t, 0.0)))});
  }
}

// (5) While lost, only a detection within reacquire_radius_m of the prediction restarts the
// track: one 3.5 m away is rejected and changes nothing (the estimate is bit for bit that of a
// copy which never saw it); one 2.5 m away restarts it there.
TEST(Tracker, FarDetectionDoesNotRestartALostTrack) {
  TrackerConfig config;  // radius 3 m, timeout 1 s
  Tracker tracker(config);
  feed_straight_walk(tracker, 3.0);
  const double t = 4.5;  // 1.5 s without detections
  tracker.add_pose(still_vehicle(t));
  const Track lost = tracker.estimate(t);
  ASSERT_TRUE(lost.lost);
  EXPECT_NEAR(lost.position_m.x(), 2.0 + kWalkSpeed * t, 0.05);
  const Tracker untouched = tracker;
  const Vec2 far = lost.position_m + Vec2(0.0, 3.5);
  tracker.update(t, {detect(still_vehicle(t), chest(far))});
  const Track after_far = tracker.estimate(t + 0.1);
  const Track reference = untouched.estimate(t + 0.1);
  EXPECT_TRUE(after_far.lost);
  EXPECT_EQ(after_far.accepted, lost.accepted);
  EXPECT_EQ(after_far.rejected, lost.rejected + 1);
  EXPECT_EQ(after_far.position_m, reference.position_m);
  EXPECT_EQ(after_far.velocity_mps, reference.velocity_mps);
  EXPECT_EQ(after_far.covariance, reference.covariance);

  // Within the radius: restarted at the detection.
  const double t2 = t + 0.05;
  tracker.add_pose(still_vehicle(t2));
  const Vec2 near = tracker.estimate(t2).position_m + Vec2(0.0, 2.5);
  tracker.update(t2, {detect(still_vehicle(t2), chest(near))});
  const Track restarted = tracker.estimate(t2);
  EXPECT_FALSE(restarted.lost);
  EXPECT_EQ(restarted.accepted, lost.accepted + 1);
  EXPECT_NEAR((restarted.position_m - near).norm(), 0.0, 1e-9);
  EXPECT_EQ(restarted.velocity_mps, Vec2(0.0, 0.0));
  EXPECT_DOUBLE_EQ(restarted.covariance(3, 3), 1.0);
}

// While tracking (not lost), a detection 1 m off the prediction is far outside the gate: rejected,
// and the track is as if the frame had had nothing.
TEST(Tracker, GateRejectsAnOutlierWhileTracking) {
  Tracker tracker{TrackerConfig{}};
  feed_straight_walk(tracker, 3.0);
  const double t = 3.05;
  tracker.add_pose(still_vehicle(t));
  const Tracker untouched = tracker;
  const Track before = tracker.estimate(t);
  tracker.update(t, {detect(still_vehicle(t), chest(before.position_m + Vec2(0.0, 1.0)))});
  const Track after = tracker.estimate(t);
  EXPECT_FALSE(after.lost);
  EXPECT_EQ(after.rejected, before.rejected + 1);
  EXPECT_EQ(after.accepted, before.accepted);
  EXPECT_EQ(after.position_m, untouched.estimate(t).position_m);
  // The true one next to it in the same frame is the one used.
  tracker.add_pose(still_vehicle(t + 0.05));
  const Vec2 person(2.0 + kWalkSpeed * (t + 0.05), 0.0);
  tracker.update(t + 0.05, {detect(still_vehicle(t + 0.05), chest(person + Vec2(0.0, 1.0))),
                            detect(still_vehicle(t + 0.05), chest(person))});
  const Track used = tracker.estimate(t + 0.05);
  EXPECT_EQ(used.accepted, before.accepted + 1);
  EXPECT_EQ(used.rejected, before.rejected + 2);
  EXPECT_LT((used.position_m - person).norm(), 0.01);
}

// (6) The pose of the measurement time places a detection: a vehicle flying sideways at 2 m/s
// and yawing at 1 rad/s, a person standing still, noise-free detections delivered 0.05 s late
// with the poses up to delivery already given. The detection that confirms the track starts it
// at the person exactly; the pose of the delivery time would put it ~0.1 m (2 m/s x 0.05 s) plus
// range x 0.05 rad off. A measurement time between two poses takes the earlier one.
TEST(Tracker, UsesThePoseOfTheMeasurementTime) {
  const Vec2 person(3.0, 0.5);
  const auto moving = [](double t) {
    VehicleSample v;
    v.time_s = t;
    v.position_m = Vec3(0.0, 2.0 * t, kFollowHeight);
    v.euler_rad = Vec3(0.03, 0.05, 1.0 * t - 0.5);
    return v;
  };
  Tracker tracker{TrackerConfig{}};
  for (int k = 0; k <= 100; ++k) tracker.add_pose(moving(k * kPoseDt));
  const double tm = 1.0 - kLatencyS;
  // The frame before confirms it (a track starts on two agreeing frames, at the second).
  tracker.update(tm - 0.05, {detect(moving(tm - 0.05), chest(person))});
  ASSERT_FALSE(tracker.estimate(tm - 0.05).initialised);
  const DetectionIn d = detect(moving(tm), chest(person));
  tracker.update(tm, {d});
  const Track track = tracker.estimate(tm);
  ASSERT_TRUE(track.initialised);
  const double error = (track.position_m - person).norm();
  const double current_pose_error = (ground_point(moving(1.0), d) - person).norm();
  std::cout << "pose lookup: error with the measurement's pose " << error
            << " m, with the current pose " << current_pose_error << " m\n";
  EXPECT_LT(error, 1e-9);
  EXPECT_GT(current_pose_error, 0.1);

  // Between poses (0.955: poses at 0.95 and 0.96): the one at 0.95.
  Tracker between{TrackerConfig{}};
  for (int k = 0; k <= 100; ++k) between.add_pose(moving(k * kPoseDt));
  between.update(0.9, {detect(moving(0.9), chest(person))});  // the confirming frame before
  between.update(0.955, {d});
  EXPECT_LT((between.estimate(0.955).position_m - person).norm(), 1e-9);

  // No pose at or before the measurement time: dropped, counted.
  Tracker early{TrackerConfig{}};
  early.add_pose(moving(0.5));
  early.update(0.49, {d});
  EXPECT_FALSE(early.estimate(0.5).initialised);
  EXPECT_EQ(early.estimate(0.5).rejected, 1u);

  // About 2 s of poses are kept: with poses to 5 s, a frame of 2.9 s finds none, 3.0 s does.
  Tracker old_frame{TrackerConfig{}};
  Tracker kept_frame{TrackerConfig{}};
  for (int k = 0; k <= 500; ++k) {
    old_frame.add_pose(moving(k * kPoseDt));
    kept_frame.add_pose(moving(k * kPoseDt));
  }
  // (Each followed by a frame at 3.05 s: the dropped one is no candidate to confirm it.)
  old_frame.update(2.9, {d});
  old_frame.update(3.05, {detect(moving(3.05), chest(person))});
  kept_frame.update(3.0, {detect(moving(3.0), chest(person))});
  kept_frame.update(3.05, {detect(moving(3.05), chest(person))});
  EXPECT_FALSE(old_frame.estimate(5.0).initialised);
  EXPECT_TRUE(kept_frame.estimate(5.0).initialised);
  EXPECT_LT((kept_frame.estimate(3.05).position_m - person).norm(), 1e-9);
}

// (7) The same calls give the same track bit for bit; another seed gives another.
TEST(Tracker, IsDeterministic) {
  SimOptions o;
  o.seed = 7;
  o.false_probability = 0.3;
  o.duration_s = 6.0;
  const SimResult a = simulate(o);
  const SimResult b = simulate(o);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t i = 0; i < a.samples.size(); ++i) {
    const Track& x = a.samples[i].track;
    const Track& y = b.samples[i].track;
    ASSERT_EQ(x.position_m, y.position_m) << i;
    ASSERT_EQ(x.velocity_mps, y.velocity_mps) << i;
    ASSERT_EQ(x.covariance, y.covariance) << i;
    ASSERT_EQ(x.lost, y.lost);
    ASSERT_EQ(x.time_s, y.time_s);
    ASSERT_EQ(x.last_detection_s, y.last_detection_s);
    ASSERT_EQ(x.accepted, y.accepted);
    ASSERT_EQ(x.rejected, y.rejected);
  }
  o.seed = 8;
  const SimResult c = simulate(o);
  EXPECT_NE(a.samples.back().track.position_m, c.samples.back().track.position_m);
}

// Before two agreeing detections there is no track; frames with nothing change nothing, and a
// lone detection (a false one, anywhere) starts nothing.
TEST(Tracker, NoTrackBeforeTwoAgreeingDetections) {
  Tracker tracker{TrackerConfig{}};
  Track none = tracker.estimate(1.0);
  EXPECT_FALSE(none.initialised);
  EXPECT_TRUE(none.lost);
  tracker.add_pose(still_vehicle(0.0));
  tracker.update(0.0, {});
  none = tracker.estimate(1.0);
  EXPECT_FALSE(none.initialised);
  EXPECT_EQ(none.rejected, 0u);
  // A lone detection, then one of the next frame 4 m away: no track yet (each a candidate).
  tracker.update(0.0, {detect(still_vehicle(0.0), chest(Vec2(6.0, 0.0)))});
  EXPECT_FALSE(tracker.estimate(0.0).initialised);
  tracker.add_pose(still_vehicle(0.05));
  tracker.add_pose(still_vehicle(0.1));
  tracker.update(0.05, {detect(still_vehicle(0.05), chest(Vec2(2.0, 0.0)))});
  EXPECT_FALSE(tracker.estimate(0.05).initialised);
  EXPECT_EQ(tracker.estimate(0.05).rejected, 2u);
  // The next frame agrees: the track starts there, covariance the detection's and the prior.
  tracker.update(0.1, {detect(still_vehicle(0.1), chest(Vec2(2.0, 0.0)))});
  const Track first = tracker.estimate(0.1);
  EXPECT_TRUE(first.initialised);
  EXPECT_FALSE(first.lost);
  EXPECT_EQ(first.accepted, 1u);
  EXPECT_NEAR((first.position_m - Vec2(2.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(first.covariance(2, 2), 1.0);
  // Range along x: sigma 0.03 * r projected, bearing 0.01 * r across.
  const double r = std::hypot(2.0, kChestHeight - kFollowHeight);
  const double cos_el = 2.0 / r;
  EXPECT_NEAR(first.covariance(0, 0),
              std::pow(0.03 * r * cos_el, 2) + std::pow(0.01 * r * (0.5 / r), 2) + 1e-6, 1e-12);
  EXPECT_NEAR(first.covariance(1, 1), std::pow(0.01 * r * cos_el, 2) + 1e-6, 1e-12);
  // Predicted: the CV model's covariance growth.
  const Track later = tracker.estimate(1.1);
  EXPECT_NEAR(later.covariance(0, 0) - first.covariance(0, 0),
              1.0 + TrackerConfig{}.acceleration_psd / 3.0, 1e-12);
  EXPECT_FALSE(later.lost);  // exactly lost_timeout_s: not yet
  EXPECT_TRUE(tracker.estimate(1.1 + 1e-6).lost);
}

// (8) Validation: a non-positive or non-finite parameter throws, naming it; bad detections are
// rejected (counted), never used.
TEST(Tracker, RejectsInvalidConfigurationAndDetections) {
  const auto expect_throw = [](TrackerConfig c, const std::string& name) {
    try {
      Tracker tracker(c);
      ADD_FAILURE() << name << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  };
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    TrackerConfig c;
    c.acceleration_psd = bad;
    expect_throw(c, "acceleration_psd");
    c = TrackerConfig{};
    c.gate = bad;
    expect_throw(c, "gate");
    c = TrackerConfig{};
    c.lost_timeout_s = bad;
    expect_throw(c, "lost_timeout_s");
    c = TrackerConfig{};
    c.reacquire_radius_m = bad;
    expect_throw(c, "reacquire_radius_m");
    c = TrackerConfig{};
    c.initial_velocity_sigma_mps = bad;
    expect_throw(c, "initial_velocity_sigma_mps");
  }
  EXPECT_NO_THROW(Tracker{TrackerConfig{}});

  Tracker tracker{TrackerConfig{}};
  tracker.add_pose(still_vehicle(0.0));
  DetectionIn good = detect(still_vehicle(0.0), chest(Vec2(2.0, 0.0)));
  DetectionIn nan_range = good, zero_range = good, negative_sigma = good, nan_angle = good;
  nan_range.range_m = std::numeric_limits<double>::quiet_NaN();
  zero_range.range_m = 0.0;
  negative_sigma.sigma_range_m = -0.1;
  nan_angle.azimuth_rad = std::numeric_limits<double>::infinity();
  tracker.update(0.0, {nan_range, zero_range, negative_sigma, nan_angle});
  EXPECT_FALSE(tracker.estimate(0.0).initialised);
  EXPECT_EQ(tracker.estimate(0.0).rejected, 4u);
  tracker.update(std::numeric_limits<double>::quiet_NaN(), {good});
  EXPECT_FALSE(tracker.estimate(0.0).initialised);
  EXPECT_EQ(tracker.estimate(0.0).rejected, 5u);
  tracker.update(0.0, {nan_range, good});  // the good one a candidate
  EXPECT_FALSE(tracker.estimate(0.0).initialised);
  EXPECT_EQ(tracker.estimate(0.0).rejected, 7u);
  tracker.add_pose(still_vehicle(0.5));
  tracker.update(0.5, {good});  // confirmed
  EXPECT_TRUE(tracker.estimate(0.5).initialised);
  EXPECT_EQ(tracker.estimate(0.5).accepted, 1u);
  // A frame older than the state: dropped (frames come in order).
  tracker.update(0.4, {good});
  EXPECT_EQ(tracker.estimate(0.5).rejected, 8u);
  EXPECT_EQ(tracker.estimate(0.5).accepted, 1u);
}

}  // namespace
}  // namespace uav::tracker
