// The planned target (report sections 3.6-3.7): RRT-Connect through voxel maps built here with
// OctoMap, Bezier-rounded corners, and the walker that moves the person along the result.
#include "target/planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace uav::target {
namespace {

constexpr double kResolution = 0.05;     // [m] the scenarios' map resolution
constexpr double kObstacleHeight = 3.0;  // [m] taller than a person
constexpr double kPersonHeight = 2.0;    // [m] the height band that blocks the target

// ---- Map building: a voxel is occupied when its centre lies inside the solid ----------------

template <class Inside>
void fill(octomap::OcTree& map, double x_lo, double x_hi, double y_lo, double y_hi, double z_lo,
          double z_hi, Inside inside) {
  auto centres = [](double lo, double hi) {
    std::vector<double> out;
    for (long k = static_cast<long>(std::floor(lo / kResolution)); (k + 0.5) * kResolution <= hi;
         ++k) {
      if ((k + 0.5) * kResolution >= lo) out.push_back((k + 0.5) * kResolution);
    }
    return out;
  };
  const std::vector<double> zs = centres(z_lo, z_hi);
  for (double x : centres(x_lo, x_hi)) {
    for (double y : centres(y_lo, y_hi)) {
      if (!inside(x, y)) continue;
      for (double z : zs) map.updateNode(octomap::point3d(x, y, z), true, /*lazy_eval=*/true);
    }
  }
}

void add_box(octomap::OcTree& map, double x_lo, double x_hi, double y_lo, double y_hi,
             double z_lo = 0.0, double z_hi = kObstacleHeight) {
  fill(map, x_lo, x_hi, y_lo, y_hi, z_lo, z_hi, [](double, double) { return true; });
}

void add_cylinder(octomap::OcTree& map, double cx, double cy, double radius) {
  fill(map, cx - radius, cx + radius, cy - radius, cy + radius, 0.0, kObstacleHeight,
       [=](double x, double y) { return std::hypot(x - cx, y - cy) <= radius; });
}

void add_ring(octomap::OcTree& map, double cx, double cy, double inner, double outer) {
  fill(map, cx - outer, cx + outer, cy - outer, cy + outer, 0.0, kObstacleHeight,
       [=](double x, double y) {
         const double r = std::hypot(x - cx, y - cy);
         return r >= inner && r <= outer;
       });
}

// Inner nodes are updated and equal children merged, as a received map would be: the planner must
// read pruned (larger) leaves too.
void finish(octomap::OcTree& map) {
  map.updateInnerOccupancy();
  map.prune();
}

// A wall across x = 5 (0.2 m thick, 3 m tall) with one gap [gap_lo, gap_hi] in y.
void add_wall_with_gap(octomap::OcTree& map, double gap_lo, double gap_hi) {
  add_box(map, 4.9, 5.1, -12.0, gap_lo);
  add_box(map, 4.9, 5.1, gap_hi, 12.0);
}

// A fixed cluster of 3 m cylinders between start (0, 0) and goal (20, 0), 20 of them.
void add_cluster(octomap::OcTree& map) {
  const double cylinders[][3] = {
      {3.0, 0.2, 0.4},   {3.5, -2.0, 0.5},  {4.0, 2.2, 0.3},  {5.5, -0.6, 0.5}, {6.0, 1.4, 0.4},
      {7.5, -2.5, 0.4},  {8.0, 0.3, 0.6},   {8.5, 2.8, 0.4},  {9.5, -1.2, 0.3}, {10.5, 1.0, 0.5},
      {11.0, -3.0, 0.5}, {11.5, -0.5, 0.4}, {12.5, 2.0, 0.4}, {13.5, 0.0, 0.6}, {14.0, -2.2, 0.4},
      {15.0, 1.8, 0.5},  {16.0, -0.8, 0.4}, {16.5, 3.0, 0.3}, {17.5, 0.8, 0.4}, {18.0, -2.0, 0.5}};
  for (const auto& c : cylinders) add_cylinder(map, c[0], c[1], c[2]);
}

TargetConfig planner_config(math::Vec2 start, math::Vec2 goal) {
  TargetConfig c;
  c.kind = TargetKind::kPlanner;
  c.start_m = {start.x(), start.y()};
  c.goal_m = {goal.x(), goal.y()};
  c.radius_m = 0.3;
  c.bezier_strength = 0.25;
  c.plan_time_s = 5.0;
  c.seed = 5678;
  c.bounds_m = {-2.0, 22.0, -8.0, 8.0};
  return c;
}

// ---- An independent clearance check: brute force over every blocking voxel square ------------

class BlockingSquares {
 public:
  explicit BlockingSquares(const octomap::OcTree& map) {
    std::set<std::pair<long, long>> cells;
    for (auto it = map.begin_leafs(), end = map.end_leafs(); it != end; ++it) {
      if (!map.isNodeOccupied(*it)) continue;
      const double size = it.getSize();
      const long n = std::lround(size / kResolution);
      const octomap::point3d c = it.getCoordinate();
      for (long a = 0; a < n; ++a) {
        for (long b = 0; b < n; ++b) {
          for (long m = 0; m < n; ++m) {
            const double x = c.x() - 0.5 * size + (a + 0.5) * kResolution;
            const double y = c.y() - 0.5 * size + (b + 0.5) * kResolution;
            const double z = c.z() - 0.5 * size + (m + 0.5) * kResolution;
            if (z < 0.0 || z > kPersonHeight) continue;
            cells.emplace(std::lround(x / kResolution - 0.5), std::lround(y / kResolution - 0.5));
          }
        }
      }
    }
    squares_.assign(cells.begin(), cells.end());
  }

  // Distance from p to the nearest blocking voxel square (its full footprint, not its centre).
  double clearance(const math::Vec2& p) const {
    double best = 1e9;
    for (const auto& [i, j] : squares_) {
      const double x_lo = i * kResolution, y_lo = j * kResolution;
      const double dx = std::max({x_lo - p.x(), 0.0, p.x() - x_lo - kResolution});
      const double dy = std::max({y_lo - p.y(), 0.0, p.y() - y_lo - kResolution});
      best = std::min(best, std::hypot(dx, dy));
    }
    return best;
  }

  std::size_t size() const { return squares_.size(); }

 private:
  std::vector<std::pair<long, long>> squares_;
};

struct Closest {
  double clearance_m = 1e9;
  math::Vec2 where = math::Vec2::Zero();
};

// Smallest clearance along a polyline, checked every 0.02 m (and at every vertex).
Closest closest_approach(const std::vector<math::Vec2>& path, const BlockingSquares& obstacles) {
  Closest out;
  auto visit = [&](const math::Vec2& p) {
    const double c = obstacles.clearance(p);
    if (c < out.clearance_m) out = {c, p};
  };
  visit(path.front());
  for (std::size_t k = 1; k < path.size(); ++k) {
    const math::Vec2 a = path[k - 1], b = path[k];
    const int pieces = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.02)));
    for (int q = 1; q <= pieces; ++q) visit(a + (b - a) * (static_cast<double>(q) / pieces));
  }
  return out;
}

void expect_clear(const std::vector<math::Vec2>& path, const BlockingSquares& obstacles,
                  double radius, const char* which) {
  const Closest c = closest_approach(path, obstacles);
  EXPECT_GE(c.clearance_m, radius)
      << which << " path comes within " << c.clearance_m << " m of an obstacle at (" << c.where.x()
      << ", " << c.where.y() << ")";
}

double heading(const math::Vec2& a, const math::Vec2& b) {
  return std::atan2(b.y() - a.y(), b.x() - a.x());
}

// Largest change of direction between consecutive segments of a polyline.
double max_turn(const std::vector<math::Vec2>& path) {
  double out = 0.0;
  for (std::size_t k = 2; k < path.size(); ++k) {
    const double turn =
        math::wrap_angle(heading(path[k - 1], path[k]) - heading(path[k - 2], path[k - 1]));
    out = std::max(out, std::abs(turn));
  }
  return out;
}

double distance_to_polyline(const math::Vec2& p, const std::vector<math::Vec2>& path) {
  double best = 1e9;
  for (std::size_t k = 1; k < path.size(); ++k) {
    const math::Vec2 a = path[k - 1], d = path[k] - path[k - 1];
    const double t = std::clamp((p - a).dot(d) / std::max(d.squaredNorm(), 1e-18), 0.0, 1.0);
    best = std::min(best, (a + t * d - p).norm());
  }
  return best;
}

std::string message_of(const octomap::OcTree& map, const TargetConfig& config) {
  try {
    plan_path(map, config);
  } catch (const PlanError& e) {
    return e.what();
  }
  return "(no PlanError)";
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// ---- Planning ---------------------------------------------------------------------------------

TEST(PlanPath, PassesAWallThroughItsGapWithTheTargetsClearance) {
  // GIVEN a wall across the straight line with one 1.2 m gap (0.6 m more than the disc needs)
  octomap::OcTree map(kResolution);
  add_wall_with_gap(map, 2.0, 3.2);
  finish(map);
  const TargetConfig config = planner_config({0.0, 0.0}, {10.0, 0.0});
  // WHEN the target's path is planned
  const PlannedPath path = plan_path(map, config);
  // THEN both the raw solution and the smoothed path keep the target's radius from every voxel
  // square (checked every 0.02 m, finer than the planner's own checks): a voxel is a cube, so a
  // check against centres only would let the disc clip corners.
  const BlockingSquares obstacles(map);
  expect_clear(path.waypoints, obstacles, config.radius_m, "raw");
  expect_clear(path.shortened, obstacles, config.radius_m, "shortened");
  expect_clear(path.smoothed, obstacles, config.radius_m, "smoothed");
  // ... the walk starts and ends where it was asked to
  EXPECT_EQ(path.smoothed.front(), math::Vec2(0.0, 0.0));
  EXPECT_EQ(path.smoothed.back(), math::Vec2(10.0, 0.0));
  EXPECT_EQ(path.waypoints.front(), math::Vec2(0.0, 0.0));
  EXPECT_EQ(path.waypoints.back(), math::Vec2(10.0, 0.0));
  // ... it crosses the wall's plane inside the gap (the only way through)
  for (std::size_t k = 1; k < path.smoothed.size(); ++k) {
    const math::Vec2 a = path.smoothed[k - 1], b = path.smoothed[k];
    if ((a.x() - 5.0) * (b.x() - 5.0) <= 0.0 && a.x() != b.x()) {
      const double y = a.y() + (b.y() - a.y()) * (5.0 - a.x()) / (b.x() - a.x());
      EXPECT_GT(y, 2.0 + config.radius_m - 1e-6);
      EXPECT_LT(y, 3.2 - config.radius_m + 1e-6);
    }
  }
  // ... the smoothed path is dense (the walker interpolates it) and its length is its arc length
  double length = 0.0;
  for (std::size_t k = 1; k < path.smoothed.size(); ++k) {
    const double step = (path.smoothed[k] - path.smoothed[k - 1]).norm();
    EXPECT_LE(step, kPathSpacing_m + 1e-9);
    length += step;
  }
  EXPECT_NEAR(path.length_m, length, 1e-9);
  // ... and the detour through the gap is not absurdly long (pruning removed the RRT zigzag):
  // the shortest way round is 2 * hypot(5, 2.3) = 11.0 m.
  EXPECT_LT(path.length_m, 13.0);
}

class ClusterWorld : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    map_ = new octomap::OcTree(kResolution);
    add_cluster(*map_);
    finish(*map_);
    obstacles_ = new BlockingSquares(*map_);
  }
  static void TearDownTestSuite() {
    delete obstacles_;
    delete map_;
  }
  static octomap::OcTree* map_;
  static BlockingSquares* obstacles_;
};
octomap::OcTree* ClusterWorld::map_ = nullptr;
BlockingSquares* ClusterWorld::obstacles_ = nullptr;

TEST_F(ClusterWorld, TheSameSeedGivesTheSamePathWhateverWasPlannedBefore) {
  // GIVEN a cluster of cylinders and the report's seed
  const TargetConfig config = planner_config({0.0, 0.0}, {20.0, 0.0});
  TargetConfig other = config;
  other.seed = 17;
  // WHEN the same problem is planned, then another seed, then the first seed again (OMPL's
  // process-wide seed is spent after the first plan, so only the planner's own seeded sampler
  // can make the third plan repeat the first)
  const auto begin = std::chrono::steady_clock::now();
  const PlannedPath first = plan_path(*map_, config);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  const PlannedPath between = plan_path(*map_, other);
  const PlannedPath again = plan_path(*map_, config);
  std::cout << "cluster world (" << obstacles_->size() << " blocking columns): planned in "
            << seconds * 1e3 << " ms, " << first.waypoints.size() << " raw waypoints, "
            << first.shortened.size() << " after pruning, " << first.length_m << " m, "
            << first.straight_corners << " straight corners\n";
  // THEN the raw solution and the smoothed path are identical, bit for bit
  EXPECT_EQ(first.waypoints, again.waypoints);
  EXPECT_EQ(first.smoothed, again.smoothed);
  EXPECT_EQ(first.length_m, again.length_m);
  // ... and the other seed's plan is a valid path too (it may or may not differ)
  expect_clear(between.smoothed, *obstacles_, config.radius_m, "seed 17 smoothed");
  std::cout << "seed 17 gives " << (between.waypoints == first.waypoints ? "the same" : "another")
            << " raw path\n";
}

TEST_F(ClusterWorld, EverySeedGivesARepeatableCollisionFreePath) {
  // GIVEN several seeds on the cluster world
  for (std::uint32_t seed : {0u, 1u, 2u, 3u, 42u, 5678u, 4294967295u}) {
    TargetConfig config = planner_config({0.0, 0.0}, {20.0, 0.0});
    config.seed = seed;
    // WHEN each is planned twice
    const PlannedPath a = plan_path(*map_, config);
    const PlannedPath b = plan_path(*map_, config);
    // THEN each plan repeats itself and keeps the radius along the raw and the smoothed path
    EXPECT_EQ(a.waypoints, b.waypoints) << "seed " << seed;
    EXPECT_EQ(a.smoothed, b.smoothed) << "seed " << seed;
    expect_clear(a.waypoints, *obstacles_, config.radius_m, "raw");
    expect_clear(a.smoothed, *obstacles_, config.radius_m, "smoothed");
    EXPECT_EQ(a.smoothed.back(), math::Vec2(20.0, 0.0)) << "seed " << seed;
  }
}

TEST(PlanPath, OnlyVoxelsUpToAPersonsHeightBlock) {
  // GIVEN a beam across the straight line above a person's head (2.2-3 m) and a 0.3 m curb
  // across it further on
  octomap::OcTree map(kResolution);
  add_box(map, 2.9, 3.1, -3.0, 3.0, 2.2, 3.0);
  add_box(map, 6.9, 7.1, -1.0, 1.0, 0.0, 0.3);
  finish(map);
  TargetConfig config = planner_config({0.0, 0.0}, {10.0, 0.0});
  // WHEN planned
  const PlannedPath path = plan_path(map, config);
  // THEN the target walks under the beam (the path crosses x = 3 near y = 0: the first stretch
  // is straight) but around the curb (clear of it by the radius)
  const BlockingSquares obstacles(map);
  expect_clear(path.smoothed, obstacles, config.radius_m, "smoothed");
  EXPECT_GE(path.shortened.size(), 3u) << "the curb must force a detour";
  for (const math::Vec2& p : path.smoothed) {
    if (std::abs(p.x() - 3.0) < 0.05) {
      EXPECT_LT(std::abs(p.y()), 1.0) << "at x = " << p.x();
    }
  }
  // ... and the check itself sees only the curb's 4 x 40 voxel columns, not the beam's
  EXPECT_EQ(obstacles.size(), 160u);
}

TEST(PlanPath, RefusesAGoalInsideAnObstacleNamingTheGoal) {
  // GIVEN a cylinder standing on the goal
  octomap::OcTree map(kResolution);
  add_cylinder(map, 10.0, 0.0, 0.5);
  finish(map);
  // WHEN planned THEN a PlanError names the goal, its coordinates and the radius, not the start
  const std::string message = message_of(map, planner_config({0.0, 0.0}, {10.0, 0.0}));
  EXPECT_TRUE(contains(message, "goal (10.00, 0.00)")) << message;
  EXPECT_TRUE(contains(message, "0.30 m")) << message;
  EXPECT_FALSE(contains(message, "start")) << message;
}

TEST(PlanPath, RefusesAStartWhoseDiscOverlapsAVoxelCube) {
  // GIVEN a box whose nearest voxel cube is 0.25 m from the start while that voxel's centre is
  // 0.275 m away, and a target radius of 0.26 m between the two
  octomap::OcTree map(kResolution);
  add_box(map, 0.25, 1.0, -1.0, 1.0);
  finish(map);
  TargetConfig config = planner_config({0.0, 0.0}, {10.0, 0.0});
  config.radius_m = 0.26;
  // WHEN planned THEN the start is refused: the cube counts, not just its centre
  const std::string message = message_of(map, config);
  EXPECT_TRUE(contains(message, "start (0.00, 0.00)")) << message;
  EXPECT_TRUE(contains(message, "obstacle")) << message;
}

TEST(PlanPath, RefusesAStartOutsideTheBounds) {
  // GIVEN an empty map and a start left of xmin = -2
  octomap::OcTree map(kResolution);
  // WHEN planned THEN the start is named as outside the bounds
  const std::string message = message_of(map, planner_config({-20.0, 0.0}, {10.0, 0.0}));
  EXPECT_TRUE(contains(message, "start (-20.00, 0.00)")) << message;
  EXPECT_TRUE(contains(message, "outside")) << message;
}

TEST(PlanPath, AnEnclosedGoalGivesNoPathWithinTheTimeLimit) {
  // GIVEN a goal inside a closed ring (nothing can reach it) and a 1 s time limit
  octomap::OcTree map(kResolution);
  add_ring(map, 10.0, 0.0, 1.0, 1.2);
  finish(map);
  TargetConfig config = planner_config({0.0, 0.0}, {10.0, 0.0});
  config.plan_time_s = 1.0;
  // WHEN planned
  const auto begin = std::chrono::steady_clock::now();
  const std::string message = message_of(map, config);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
  // THEN the planner gives up with the "no path" error (not an approximate path), after about
  // the time limit: it did search, and it did stop
  EXPECT_TRUE(contains(message, "no path from (0.00, 0.00) to (10.00, 0.00) within 1 s"))
      << message;
  EXPECT_GE(seconds, 0.95);
  EXPECT_LT(seconds, 2.0);
}

TEST(PlanPath, RoundsTheCornersOfTheShortenedPath) {
  // GIVEN a wall whose gap is far off the straight line, so the path has to turn sharply
  octomap::OcTree map(kResolution);
  add_wall_with_gap(map, 4.0, 5.4);
  finish(map);
  const TargetConfig config = planner_config({0.0, 0.0}, {10.0, 0.0});
  // WHEN planned
  const PlannedPath path = plan_path(map, config);
  const double sharpest = max_turn(path.shortened);
  const double smoothed = max_turn(path.smoothed);
  std::cout << "sharpest shortened corner " << sharpest << " rad, largest turn between smoothed "
            << "segments " << smoothed << " rad, " << path.straight_corners << " straight\n";
  // THEN the shortened path does turn (else there is nothing to round) ...
  ASSERT_GT(sharpest, 0.5);
  // ... every corner got its Bezier curve, and no two consecutive smoothed segments turn by more
  // than a fifth of the sharpest corner
  EXPECT_EQ(path.straight_corners, 0u);
  EXPECT_LT(smoothed, 0.2 * sharpest);
  expect_clear(path.smoothed, BlockingSquares(map), config.radius_m, "smoothed");
}

TEST(PlanPath, CornersFollowTheQuadraticBezierOfStrengthOneQuarter) {
  // GIVEN one box in the middle of an open field: the corners around it have room
  octomap::OcTree map(kResolution);
  add_box(map, 4.0, 6.0, -1.5, 1.5);
  finish(map);
  const TargetConfig config = planner_config({0.0, 0.0}, {10.0, 0.0});
  // WHEN planned
  const PlannedPath path = plan_path(map, config);
  ASSERT_GE(path.shortened.size(), 3u);
  ASSERT_EQ(path.straight_corners, 0u);
  // THEN at every corner P_i the smoothed path passes through the curve's midpoint
  // B(1/2) = A/4 + P_i/2 + B/4 with A = P_i - s (P_i - P_{i-1}), B = P_i + s (P_{i+1} - P_i),
  // s = 0.25 (CoppeliaSim's quadraticBezier with strength 0.25), and not through P_i itself
  const double s = config.bezier_strength;
  for (std::size_t i = 1; i + 1 < path.shortened.size(); ++i) {
    const math::Vec2 p = path.shortened[i];
    const math::Vec2 a = p - s * (p - path.shortened[i - 1]);
    const math::Vec2 b = p + s * (path.shortened[i + 1] - p);
    const math::Vec2 middle = 0.25 * a + 0.5 * p + 0.25 * b;
    EXPECT_LT(distance_to_polyline(middle, path.smoothed), 2e-3) << "corner " << i;
    if ((middle - p).norm() > 0.01) {
      EXPECT_GT(distance_to_polyline(p, path.smoothed), 0.5 * (middle - p).norm())
          << "corner " << i;
    }
  }
}

// ---- Walking ----------------------------------------------------------------------------------

// 2 m along +x, a left quarter circle of radius 1 m, then 2 m along +y; points every ~1 cm.
std::vector<math::Vec2> bend() {
  std::vector<math::Vec2> out;
  for (int k = 0; k <= 200; ++k) out.emplace_back(0.01 * k, 0.0);
  for (int k = 1; k <= 157; ++k) {
    const double angle = 0.5 * math::kPi * k / 157.0;
    out.emplace_back(2.0 + std::sin(angle), 1.0 - std::cos(angle));
  }
  for (int k = 1; k <= 200; ++k) out.emplace_back(3.0, 1.0 + 0.01 * k);
  return out;
}

constexpr double kSpeed = 0.8;
constexpr double kDelay = 2.0;

TEST(PathWalker, WalksAtConstantSpeedAlongThePath) {
  // GIVEN a walker on a line-arc-line path after a 2 s delay
  const PathWalker walker(bend(), kSpeed, kDelay);
  // WHEN positions 10 ms apart are differenced while walking
  // Constant speed until the braking ramp before the goal.
  const double end =
      kDelay + (walker.length_m() - kSpeed * kSpeed / (2 * kStopDecel_mps2)) / kSpeed;
  for (double t = kDelay; t + 0.01 < end; t += 0.01) {
    const TargetSample a = walker.at(t), b = walker.at(t + 0.01);
    // THEN the person moves at the configured speed (arc length, not x, advances at speed) ...
    EXPECT_NEAR((b.position_m - a.position_m).norm() / 0.01, kSpeed, 2e-3) << "t = " << t;
    // ... the published velocity is the speed along the heading
    EXPECT_NEAR(a.velocity_mps.norm(), kSpeed, 1e-9);
    EXPECT_NEAR(a.velocity_mps.x(), kSpeed * std::cos(a.yaw_rad), 1e-9);
    // ... and the arc walked is speed times the time walked
    EXPECT_NEAR(a.path_length_m, kSpeed * (t - kDelay), 1e-9);
    EXPECT_FALSE(a.finished);
    EXPECT_EQ(a.position_m.z(), 0.0);
  }
  EXPECT_NEAR(walker.length_m(), 4.0 + 0.5 * math::kPi, 1e-4);
}

TEST(PathWalker, HeadingIsTangentAndYawRateMatchesItsChange) {
  const PathWalker walker(bend(), kSpeed, kDelay);
  // Constant speed until the braking ramp before the goal.
  const double end =
      kDelay + (walker.length_m() - kSpeed * kSpeed / (2 * kStopDecel_mps2)) / kSpeed;
  double largest_rate = 0.0;
  for (double t = kDelay + 0.05; t + 0.05 < end; t += 0.01) {
    const TargetSample a = walker.at(t), b = walker.at(t + 1e-3);
    const math::Vec3 d = b.position_m - a.position_m;
    // GIVEN two samples 1 ms apart THEN the heading points along the motion (report section 3.7;
    // the chord over +-0.1 m lags the true tangent by at most 0.05 rad where the arc begins) ...
    EXPECT_NEAR(math::wrap_angle(std::atan2(d.y(), d.x()) - a.yaw_rad), 0.0, 0.06) << "t = " << t;
    // ... and the published yaw rate is the yaw's change (the controller feeds it forward)
    EXPECT_NEAR(math::wrap_angle(b.yaw_rad - a.yaw_rad) / 1e-3, a.yaw_rate_radps, 0.02)
        << "t = " << t;
    largest_rate = std::max(largest_rate, std::abs(a.yaw_rate_radps));
  }
  // ... the rate on the arc is speed / radius, never more (no spikes at the joints)
  EXPECT_NEAR(walker.at(kDelay + (2.0 + 0.25 * math::kPi) / kSpeed).yaw_rate_radps, kSpeed / 1.0,
              0.01);
  EXPECT_LT(largest_rate, 1.01 * kSpeed);
  // ... and on the straight parts away from the arc the heading is exact and the rate zero
  EXPECT_NEAR(walker.at(kDelay + 1.0 / kSpeed).yaw_rad, 0.0, 1e-12);
  EXPECT_NEAR(walker.at(kDelay + 1.0 / kSpeed).yaw_rate_radps, 0.0, 1e-12);
}

TEST(PathWalker, StandsAtTheStartBeforeTheDelay) {
  // GIVEN a walker with a 2 s delay WHEN sampled before it THEN it stands at the first point,
  // facing along the path, not finished
  const PathWalker walker(bend(), kSpeed, kDelay);
  for (double t : {0.0, 1.0, 1.99}) {
    const TargetSample s = walker.at(t);
    EXPECT_EQ(s.position_m, math::Vec3::Zero()) << "t = " << t;
    EXPECT_EQ(s.velocity_mps, math::Vec3::Zero());
    EXPECT_EQ(s.yaw_rate_radps, 0.0);
    EXPECT_NEAR(s.yaw_rad, 0.0, 1e-12);
    EXPECT_EQ(s.path_length_m, 0.0);
    EXPECT_FALSE(s.finished);
    EXPECT_EQ(s.time_s, t);
  }
  // ... and a moment after the delay it is walking
  EXPECT_GT(walker.at(kDelay + 0.1).position_m.x(), 0.07);
}

TEST(PathWalker, StopsAtTheEndFacingTheLastDirection) {
  // GIVEN a walker WHEN sampled at and after the end of the path THEN it stands at the last
  // point, facing the last direction (+y), velocity and yaw rate zero, finished
  const PathWalker walker(bend(), kSpeed, kDelay);
  // Arrival: constant speed up to the braking ramp, then v / a of braking.
  const double braking_m = kSpeed * kSpeed / (2 * kStopDecel_mps2);
  const double end = kDelay + (walker.length_m() - braking_m) / kSpeed + kSpeed / kStopDecel_mps2;
  EXPECT_FALSE(walker.at(end - 0.05).finished);
  for (double t : {end, end + 0.5, end + 100.0}) {
    const TargetSample s = walker.at(t);
    EXPECT_TRUE(s.finished) << "t = " << t;
    EXPECT_NEAR((s.position_m - math::Vec3(3.0, 3.0, 0.0)).norm(), 0.0, 1e-12);
    EXPECT_EQ(s.velocity_mps, math::Vec3::Zero());
    EXPECT_EQ(s.yaw_rate_radps, 0.0);
    EXPECT_NEAR(s.yaw_rad, 0.5 * math::kPi, 1e-9);
    EXPECT_NEAR(s.path_length_m, walker.length_m(), 1e-12);
  }
}

TEST(PathWalker, BrakesSmoothlyBeforeTheGoal) {
  // GIVEN a walker WHEN it nears the goal THEN it slows at kStopDecel_mps2 (a person does not stop
  // dead, and a follower cannot brake from walking speed in one tick): the speed falls linearly
  // to zero and the position never jumps.
  const PathWalker walker(bend(), kSpeed, 0.0);
  const double braking_m = kSpeed * kSpeed / (2 * kStopDecel_mps2);
  const double brake_t = (walker.length_m() - braking_m) / kSpeed;
  for (double tau = 0.05; tau < kSpeed / kStopDecel_mps2 - 0.05; tau += 0.1) {
    const TargetSample a = walker.at(brake_t + tau);
    EXPECT_NEAR(a.velocity_mps.norm(), kSpeed - kStopDecel_mps2 * tau, 1e-9) << "tau = " << tau;
    const double step = (walker.at(brake_t + tau + 1e-3).position_m - a.position_m).norm();
    EXPECT_NEAR(step / 1e-3, a.velocity_mps.norm(), 2e-3);
    EXPECT_FALSE(a.finished);
  }
}

TEST(PathWalker, WalksAPlannedPathFromStartToGoal) {
  // GIVEN a planned path through the gap of a wall
  octomap::OcTree map(kResolution);
  add_wall_with_gap(map, 2.0, 3.2);
  finish(map);
  const PlannedPath path = plan_path(map, planner_config({0.0, 0.0}, {10.0, 0.0}));
  const PathWalker walker(path.smoothed, kSpeed, 0.0);
  // WHEN walked THEN its length is the path's, it keeps the speed on the rounded corners (the
  // 0.05 m chords of a curve are hardly shorter than the curve) and it arrives at the goal
  EXPECT_NEAR(walker.length_m(), path.length_m, 1e-9);
  const double end = (walker.length_m() - kSpeed * kSpeed / (2 * kStopDecel_mps2)) / kSpeed;
  for (double t = 0.0; t + 0.01 < end; t += 0.01) {
    const double step = (walker.at(t + 0.01).position_m - walker.at(t).position_m).norm();
    EXPECT_NEAR(step / 0.01, kSpeed, 0.01 * kSpeed) << "t = " << t;
  }
  const TargetSample last = walker.at(end + kSpeed / kStopDecel_mps2 + 0.01);
  EXPECT_TRUE(last.finished);
  EXPECT_NEAR((last.position_m - math::Vec3(10.0, 0.0, 0.0)).norm(), 0.0, 1e-12);
}

TEST(PathWalker, RefusesAnEmptyPath) {
  EXPECT_THROW(PathWalker({}, kSpeed, 0.0), std::invalid_argument);
  EXPECT_THROW(PathWalker({math::Vec2(0, 0), math::Vec2(1, 0)}, -1.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace uav::target
