// Unit tests of the obstacle world (uav::world): rasterising boxes, cylinders and walls into an
// OcTree (occupied where a voxel centre lies inside the solid, nothing outside, heights kept),
// the binary round trip and its refusal of malformed streams, map files (.bt, .ot, missing,
// foreign), and Clearance against known geometry and against a brute-force search.
#include "uav/world.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "uav/math.hpp"
#include "uav/scenario.hpp"

namespace uav::world {
namespace {

using math::Vec3;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRes = 0.05;

Obstacle box(Vec3 centre, Vec3 size, double yaw = 0.0) {
  Obstacle o;
  o.kind = Obstacle::Kind::kBox;
  o.center_m = {centre.x(), centre.y(), centre.z()};
  o.size_m = {size.x(), size.y(), size.z()};
  o.yaw_rad = yaw;
  return o;
}

Obstacle cylinder(double x, double y, double radius, double height) {
  Obstacle o;
  o.kind = Obstacle::Kind::kCylinder;
  o.base_m = {x, y};
  o.radius_m = radius;
  o.height_m = height;
  return o;
}

Obstacle wall(double x0, double y0, double x1, double y1, double thickness, double height) {
  Obstacle o;
  o.kind = Obstacle::Kind::kWall;
  o.from_m = {x0, y0};
  o.to_m = {x1, y1};
  o.thickness_m = thickness;
  o.height_m = height;
  return o;
}

WorldConfig world_of(std::vector<Obstacle> obstacles, double resolution = kRes) {
  WorldConfig w;
  w.resolution_m = resolution;
  w.obstacles = std::move(obstacles);
  return w;
}

bool occupied(const octomap::OcTree& map, const Vec3& p) {
  const octomap::OcTreeNode* node = map.search(p.x(), p.y(), p.z());
  return node != nullptr && map.isNodeOccupied(node);
}

// Every occupied voxel at the finest level, as integer keys (pruned leaves expanded).
std::set<std::tuple<int, int, int>> occupied_voxels(const octomap::OcTree& map) {
  std::set<std::tuple<int, int, int>> voxels;
  const double res = map.getResolution();
  for (auto it = map.begin_leafs(), end = map.end_leafs(); it != end; ++it) {
    if (!map.isNodeOccupied(*it)) continue;
    const int n = static_cast<int>(std::lround(it.getSize() / res));
    const double lo = -0.5 * it.getSize() + 0.5 * res;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k) {
          const octomap::OcTreeKey key = map.coordToKey(
              it.getX() + lo + i * res, it.getY() + lo + j * res, it.getZ() + lo + k * res);
          voxels.emplace(key[0], key[1], key[2]);
        }
  }
  return voxels;
}

std::string temp_path(const std::string& name) { return testing::TempDir() + name; }

TEST(BuildMapTest, AlignedBoxFillsExactlyItsVoxels) {
  // GIVEN a box whose faces lie on voxel boundaries: x 1.0..1.4, y 1.7..2.3, z 0..1
  const auto map = build_map(world_of({box({1.2, 2.0, 0.5}, {0.4, 0.6, 1.0})}));
  // THEN it holds exactly 8 x 12 x 20 occupied voxels: one per voxel centre inside the box
  EXPECT_EQ(occupied_voxels(*map).size(), 8u * 12u * 20u);
  // AND the voxels along each face are occupied while those half a voxel outside are not
  EXPECT_TRUE(occupied(*map, {1.025, 2.0, 0.5}));
  EXPECT_TRUE(occupied(*map, {1.375, 2.0, 0.5}));
  EXPECT_TRUE(occupied(*map, {1.2, 1.725, 0.5}));
  EXPECT_TRUE(occupied(*map, {1.2, 2.275, 0.975}));
  EXPECT_TRUE(occupied(*map, {1.2, 2.0, 0.025}));
  EXPECT_FALSE(occupied(*map, {0.975, 2.0, 0.5}));
  EXPECT_FALSE(occupied(*map, {1.425, 2.0, 0.5}));
  EXPECT_FALSE(occupied(*map, {1.2, 1.675, 0.5}));
  EXPECT_FALSE(occupied(*map, {1.2, 2.325, 0.5}));
  // AND its height is respected: nothing above the top or below the bottom face
  EXPECT_FALSE(occupied(*map, {1.2, 2.0, 1.025}));
  EXPECT_FALSE(occupied(*map, {1.2, 2.0, -0.025}));
}

TEST(BuildMapTest, YawedBoxIsTurned) {
  // GIVEN a 1.0 x 0.2 box turned by 45 degrees about z
  const auto map = build_map(world_of({box({0.0, 0.0, 0.5}, {1.0, 0.2, 1.0}, math::kPi / 4)}));
  // THEN points along its turned long axis are inside (0.45 m out along the diagonal)
  EXPECT_TRUE(occupied(*map, {0.3, 0.3, 0.5}));
  EXPECT_TRUE(occupied(*map, {-0.3, -0.3, 0.5}));
  // AND points along the unturned x axis at the same distance are outside: the box is only
  // 0.1 m thick across, so 0.45 m along x is 0.32 m across it
  EXPECT_FALSE(occupied(*map, {0.45, 0.0, 0.5}));
  EXPECT_FALSE(occupied(*map, {-0.3, 0.3, 0.5}));
}

TEST(BuildMapTest, CylinderIsRoundAndStandsOnTheGround) {
  // GIVEN a cylinder of radius 0.3 m and height 2 m on the ground at (4.0, 0.5)
  const auto map = build_map(world_of({cylinder(4.0, 0.5, 0.3, 2.0)}));
  // THEN voxel centres within the radius are occupied, from the ground to the top voxel
  EXPECT_TRUE(occupied(*map, {4.025, 0.525, 0.025}));
  EXPECT_TRUE(occupied(*map, {4.275, 0.525, 1.975}));  // r = 0.276
  // AND a centre just beyond the radius is not (r = 0.326)
  EXPECT_FALSE(occupied(*map, {4.325, 0.525, 1.0}));
  // AND the corner of its bounding square is not (r = 0.389): it is round, not square
  EXPECT_FALSE(occupied(*map, {4.275, 0.775, 1.0}));
  // AND the height is respected: nothing above 2 m and nothing below the ground
  EXPECT_FALSE(occupied(*map, {4.025, 0.525, 2.025}));
  EXPECT_FALSE(occupied(*map, {4.025, 0.525, -0.025}));
  // AND the voxel count matches the volume pi r^2 h to within the staircase of the rim (the
  // ring of voxels cut by the circle is about 2 pi r / res = 38 voxels a layer, 6% of ~565)
  const double expected = math::kPi * 0.3 * 0.3 * 2.0 / std::pow(kRes, 3);
  EXPECT_NEAR(static_cast<double>(occupied_voxels(*map).size()), expected, 0.06 * expected);
}

TEST(BuildMapTest, WallFollowsItsSegment) {
  // GIVEN a wall 0.2 m thick and 1.5 m high along the diagonal from (0, 0) to (2, 2)
  const auto map = build_map(world_of({wall(0.0, 0.0, 2.0, 2.0, 0.2, 1.5)}));
  const Vec3 across = Vec3(-1.0, 1.0, 0.0).normalized();
  const Vec3 mid(1.0, 1.0, 0.7);
  // THEN the segment and points within half the thickness of it are occupied
  EXPECT_TRUE(occupied(*map, mid));
  EXPECT_TRUE(occupied(*map, mid + 0.06 * across));
  EXPECT_TRUE(occupied(*map, mid - 0.06 * across));
  // AND points farther than half the thickness plus a voxel diagonal are not
  EXPECT_FALSE(occupied(*map, mid + 0.2 * across));
  EXPECT_FALSE(occupied(*map, mid - 0.2 * across));
  // AND it ends at its end points: nothing 0.15 m past (2, 2) along the segment
  EXPECT_FALSE(occupied(*map, {2.11, 2.11, 0.7}));
  EXPECT_TRUE(occupied(*map, {1.9, 1.9, 0.7}));
  // AND the height is respected
  EXPECT_TRUE(occupied(*map, {1.0, 1.0, 1.475}));
  EXPECT_FALSE(occupied(*map, {1.0, 1.0, 1.525}));
}

TEST(BuildMapTest, EmptyWorldGivesAnEmptyMapAtItsResolution) {
  // GIVEN a world without obstacles or map file
  const auto map = build_map(world_of({}, 0.1));
  // THEN the map is empty and keeps the configured resolution
  EXPECT_EQ(map->size(), 0u);
  EXPECT_DOUBLE_EQ(map->getResolution(), 0.1);
}

TEST(BuildMapTest, ObstacleBeyondTheAddressableRangeIsRefused) {
  // GIVEN a box 2 km away: an OcTree at 5 cm reaches only +-1638 m
  // THEN building the map fails, naming the obstacle
  try {
    build_map(world_of({cylinder(0.0, 0.0, 0.3, 1.0), box({2000.0, 0.0, 0.5}, {1, 1, 1})}));
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("world.obstacles[1]"), std::string::npos) << e.what();
  }
}

TEST(BuildMapTest, TwentyCylindersRasteriseWellUnderASecond) {
  // GIVEN a world of 20 cylinders 3 m tall at 5 cm (a scenario-sized world)
  std::vector<Obstacle> obstacles;
  for (int i = 0; i < 20; ++i) obstacles.push_back(cylinder(i * 1.3, (i % 4) * 1.1, 0.3, 3.0));
  // WHEN it is rasterised
  const auto start = std::chrono::steady_clock::now();
  const auto map = build_map(world_of(obstacles));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // THEN it takes well under the second a service may spend on start-up (a loose bound: the
  // measured time on a slow machine is a few tens of milliseconds, the bound allows sanitizers)
  EXPECT_LT(seconds, 1.0);
  EXPECT_GT(map->getNumLeafNodes(), 0u);
}

TEST(BytesTest, RoundTripKeepsEveryOccupiedVoxel) {
  // GIVEN a map of all three kinds of primitive (pruned leaves of several sizes included)
  const auto map =
      build_map(world_of({box({1.2, 2.0, 0.5}, {0.8, 0.8, 1.6}, 0.3), cylinder(4.0, 0.5, 0.3, 2.0),
                          wall(-2.0, -1.0, 1.0, -3.0, 0.2, 1.5)}));
  // WHEN it is written to bytes and read back
  const std::vector<std::uint8_t> bytes = to_bytes(*map);
  const auto back = from_bytes(bytes);
  // THEN the resolution and the set of occupied voxels are unchanged
  EXPECT_DOUBLE_EQ(back->getResolution(), kRes);
  const auto before = occupied_voxels(*map);
  EXPECT_GT(before.size(), 1000u);
  EXPECT_EQ(occupied_voxels(*back), before);
}

TEST(BytesTest, EmptyMapRoundTrips) {
  // GIVEN an empty map at 0.2 m
  const auto map = build_map(world_of({}, 0.2));
  // WHEN it goes through bytes
  const auto back = from_bytes(to_bytes(*map));
  // THEN it comes back empty at the same resolution
  EXPECT_EQ(back->size(), 0u);
  EXPECT_DOUBLE_EQ(back->getResolution(), 0.2);
}

TEST(BytesTest, GarbageAndTruncatedStreamsAreRefused) {
  // GIVEN the bytes of a valid map
  const auto map = build_map(world_of({cylinder(0.0, 0.0, 0.3, 1.0)}));
  const std::vector<std::uint8_t> good = to_bytes(*map);
  // THEN an empty buffer, random bytes, a cut-off stream, one with a byte too many and one whose
  // node count disagrees with its header are all refused with an exception, never parsed
  EXPECT_THROW(from_bytes({}), std::runtime_error);
  std::mt19937 rng(3);
  std::vector<std::uint8_t> noise(4096);
  for (auto& b : noise) b = static_cast<std::uint8_t>(rng());
  EXPECT_THROW(from_bytes(noise), std::runtime_error);
  for (const std::size_t cut : {good.size() / 2, good.size() - 1}) {
    EXPECT_THROW(from_bytes(std::vector<std::uint8_t>(good.begin(), good.begin() + cut)),
                 std::runtime_error)
        << "cut at " << cut;
  }
  std::vector<std::uint8_t> longer = good;
  longer.push_back(0);
  EXPECT_THROW(from_bytes(longer), std::runtime_error);
  // A header that lies about the node count.
  std::string text(good.begin(), good.end());
  const auto at = text.find("size ");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 5, "1");
  EXPECT_THROW(from_bytes(std::vector<std::uint8_t>(text.begin(), text.end())), std::runtime_error);
  // AND the untouched stream still parses (the checks do not refuse valid input)
  EXPECT_NO_THROW(from_bytes(good));
}

TEST(MapFileTest, MissingFileIsRefusedNamingIt) {
  // GIVEN a world naming a file that does not exist
  WorldConfig w;
  w.map_file = temp_path("no_such_world_map.bt");
  // THEN building the map fails with the file's name in the message
  try {
    build_map(w);
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(w.map_file), std::string::npos) << e.what();
  }
}

TEST(MapFileTest, ForeignFileIsRefusedNamingIt) {
  // GIVEN a file that is not an OctoMap
  WorldConfig w;
  w.map_file = temp_path("not_a_map.bt");
  std::ofstream(w.map_file) << "resolution: 0.05\nobstacles: []\n";
  // THEN it is refused with its name
  try {
    build_map(w);
    FAIL() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(w.map_file), std::string::npos) << e.what();
  }
  std::remove(w.map_file.c_str());
}

TEST(MapFileTest, BinaryFileWrittenByOctoMapLoadsBack) {
  // GIVEN a map written to a .bt file by OctoMap's own writer, at a resolution other than the
  // world's
  auto original =
      build_map(world_of({cylinder(1.0, 1.0, 0.4, 1.0), box({3, 0, 0.5}, {1, 1, 1})}, 0.1));
  const std::string path = temp_path("world_test_map.bt");
  ASSERT_TRUE(original->writeBinary(path));
  // WHEN a world names it
  WorldConfig w;
  w.resolution_m = 0.05;
  w.map_file = path;
  const auto loaded = build_map(w);
  // THEN the file's voxels and resolution are what the map holds
  EXPECT_DOUBLE_EQ(loaded->getResolution(), 0.1);
  EXPECT_EQ(occupied_voxels(*loaded), occupied_voxels(*original));
  std::remove(path.c_str());
}

TEST(MapFileTest, FullFileLoadsAndPrimitivesAreAddedToIt) {
  // GIVEN a map written as a full .ot file
  auto original = build_map(world_of({cylinder(1.0, 1.0, 0.4, 1.0)}));
  const std::string path = temp_path("world_test_map.ot");
  ASSERT_TRUE(original->write(path));
  // WHEN a world names it and adds a box
  WorldConfig w = world_of({box({3.0, 0.0, 0.5}, {0.4, 0.4, 1.0})});
  w.map_file = path;
  const auto loaded = build_map(w);
  // THEN both the file's cylinder and the box are occupied
  EXPECT_TRUE(occupied(*loaded, {1.025, 1.025, 0.5}));
  EXPECT_TRUE(occupied(*loaded, {3.025, 0.025, 0.5}));
  EXPECT_EQ(occupied_voxels(*loaded).size(), occupied_voxels(*original).size() + 8u * 8u * 20u);
  std::remove(path.c_str());
}

// A box whose faces lie on voxel boundaries: x 1.0..1.4, y -0.2..0.2, z 0..1. Voxel-aligned, so
// the rasterised cubes coincide with the box and distances to it are exact.
const Obstacle kAlignedBox = box({1.2, 0.0, 0.5}, {0.4, 0.4, 1.0});

TEST(ClearanceTest, DistancesToAKnownBox) {
  // GIVEN the aligned box
  const auto map = build_map(world_of({kAlignedBox}));
  const Clearance c(*map);
  // THEN the distance from points at known distances is right within half a voxel (it is exact
  // here: the occupied cubes coincide with the box)
  EXPECT_NEAR(c.distance_to_nearest({0.5, 0.0, 0.5}), 0.5, 0.5 * kRes);  // in front of a face
  EXPECT_NEAR(c.distance_to_nearest({1.2, 0.0, 1.3}), 0.3, 0.5 * kRes);  // above the top
  EXPECT_NEAR(c.distance_to_nearest({0.7, 0.5, 0.5}), std::hypot(0.3, 0.3), 0.5 * kRes);  // edge
  EXPECT_NEAR(c.distance_to_nearest({2.0, -0.6, 1.4}), std::sqrt(0.36 + 0.16 + 0.16),
              0.5 * kRes);  // corner
  EXPECT_NEAR(c.distance_to_nearest({0.5, 0.0, 0.5}), 0.5, 1e-9);
  // AND clearance subtracts the vehicle's radius
  EXPECT_NEAR(c.clearance({0.5, 0.0, 0.5}, 0.35), 0.15, 1e-9);
}

TEST(ClearanceTest, InsideAnObstacleIsContact) {
  // GIVEN the aligned box and a vehicle of radius 0.35 m
  const auto map = build_map(world_of({kAlignedBox}));
  const Clearance c(*map);
  // THEN a point inside the box is at distance 0, and its clearance is minus the radius
  EXPECT_EQ(c.distance_to_nearest({1.2, 0.0, 0.5}), 0.0);
  EXPECT_NEAR(c.clearance({1.2, 0.0, 0.5}, 0.35), -0.35, 1e-12);
  // AND a vehicle centred 0.2 m from the face overlaps it: negative clearance
  EXPECT_LT(c.clearance({0.8, 0.0, 0.5}, 0.35), 0.0);
}

TEST(ClearanceTest, NothingWithinTheSearchRadiusIsInfinite) {
  // GIVEN an empty map
  const auto empty = build_map(world_of({}));
  // THEN every point is infinitely clear
  EXPECT_EQ(Clearance(*empty).distance_to_nearest({0.0, 0.0, 1.0}), kInf);
  EXPECT_EQ(Clearance(*empty).clearance({0.0, 0.0, 1.0}, 0.35), kInf);
  // AND with the box 4 m away and a 3 m search radius the answer is also infinite, while a 5 m
  // radius finds it
  const auto map = build_map(world_of({kAlignedBox}));
  EXPECT_EQ(Clearance(*map, 3.0).distance_to_nearest({-3.0, 0.0, 0.5}), kInf);
  EXPECT_NEAR(Clearance(*map, 5.0).distance_to_nearest({-3.0, 0.0, 0.5}), 4.0, 1e-9);
  // AND a non-finite point has no distance at all (NaN, not a misleading number)
  EXPECT_TRUE(std::isnan(Clearance(*map).distance_to_nearest({std::nan(""), 0.0, 0.5})));
}

// The reference: the distance to every occupied leaf cube, the closest one within the radius.
double brute_force_distance(const octomap::OcTree& map, const Vec3& p, double radius) {
  double best = kInf;
  for (auto it = map.begin_leafs(), end = map.end_leafs(); it != end; ++it) {
    if (!map.isNodeOccupied(*it)) continue;
    const double h = 0.5 * it.getSize();
    const Vec3 c(it.getX(), it.getY(), it.getZ());
    const Vec3 gap = ((p - c).cwiseAbs() - Vec3::Constant(h)).cwiseMax(0.0);
    best = std::min(best, gap.norm());
  }
  return best <= radius ? best : kInf;
}

TEST(ClearanceTest, MatchesABruteForceSearchEverywhere) {
  // GIVEN a cluttered world (cylinders, a yawed box, a wall; pruned leaves of several sizes)
  std::vector<Obstacle> obstacles;
  for (int i = 0; i < 8; ++i) obstacles.push_back(cylinder(i * 1.7, (i % 3) * 1.4, 0.3, 3.0));
  obstacles.push_back(box({5.0, -2.5, 0.8}, {1.6, 0.8, 1.6}, 0.4));
  obstacles.push_back(wall(-1.0, 4.0, 9.0, 4.0, 0.2, 2.0));
  const auto map = build_map(world_of(obstacles));
  const Clearance c(*map);
  // WHEN random points in and around the world are queried
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> x(-4.0, 16.0), y(-6.0, 8.0), z(-1.0, 4.5);
  int finite = 0;
  for (int n = 0; n < 400; ++n) {
    const Vec3 p(x(rng), y(rng), z(rng));
    // THEN the grid search gives exactly the brute-force answer (same cubes, same arithmetic
    // up to rounding), including +infinity beyond the search radius
    const double expected = brute_force_distance(*map, p, 3.0);
    const double got = c.distance_to_nearest(p);
    if (std::isinf(expected)) {
      EXPECT_EQ(got, kInf) << p.transpose();
    } else {
      ++finite;
      EXPECT_NEAR(got, expected, 1e-9) << p.transpose();
    }
  }
  // AND the sample covered the interesting case (most points are near something)
  EXPECT_GT(finite, 200);
}

}  // namespace
}  // namespace uav::world
