// The walkers of a world (report 6.2's moving obstacles): person-sized cylinders that walk their
// paths at constant speed. The world role (services/world) moves them (WalkerPath, the scenario's
// default) and publishes each tick's on world/walkers; the sensors (beams), the detector
// (occlusion), the dynamics (contacts) and the recorder (clearance) take them from there, as
// WalkerSample lists (uav/types.hpp), so a world role that moves them otherwise is seen by all.
//
// A path is the walker's waypoints as a polyline, walked at speed_mps from start_s on (standing at
// the first waypoint before): loop closes it back to the first point, back_and_forth turns at each
// end, random walks between 256 points drawn uniformly in bounds_m from its seed (std::mt19937 and
// our own mapping to [0, 1), the same with any standard library), starting at the first waypoint,
// then loops. Its velocity is the walking velocity of the segment it is on (zero while standing).
//
// Walkers move, so they are not in the OctoMap: a ray meets one where it enters its cylinder
// (radius_m, from the ground to height_m), an exact intersection.
#pragma once

#include <cstddef>
#include <optional>
#include <vector>

#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav {

struct WalkerState {
  math::Vec2 position_m = math::Vec2::Zero();    // centre of its base, world frame
  math::Vec2 velocity_mps = math::Vec2::Zero();  // world frame
};

class WalkerPath {
 public:
  explicit WalkerPath(const Walker& walker);
  WalkerState at(double time_s) const;
  const Walker& walker() const { return walker_; }

 private:
  Walker walker_;
  std::vector<math::Vec2> points_;  // the polyline walked (loop: closed back to the first)
  std::vector<double> arc_;         // arc length at each point
};

// One path per walker of the world, in order.
std::vector<WalkerPath> walker_paths(const WorldConfig& world);
// Every walker of `paths` at time_s, in order, as world/walkers carries them.
std::vector<WalkerSample> walkers_at(const std::vector<WalkerPath>& paths, double time_s);

struct WalkerHit {
  std::size_t walker = 0;  // its index in the world
  double range_m = 0.0;    // from the ray's origin to where it enters the cylinder
  WalkerState state;
};

// The first walker cylinder a ray meets within [min_range_m, max_range_m], if any; `direction` is
// a unit vector. An origin inside a cylinder meets it at min_range_m.
std::optional<WalkerHit> cast_walkers(const std::vector<WalkerSample>& walkers,
                                      const math::Vec3& origin, const math::Vec3& direction,
                                      double min_range_m, double max_range_m);
// The same with the walkers of `walkers` at time_s.
std::optional<WalkerHit> cast_walkers(const std::vector<WalkerPath>& walkers, double time_s,
                                      const math::Vec3& origin, const math::Vec3& direction,
                                      double min_range_m, double max_range_m);

// Another vehicle of the run, as the beams meet it: a sphere of the vehicle's radius, moving.
struct MovingSphere {
  math::Vec3 centre_m = math::Vec3::Zero();
  double radius_m = 0.0;
  math::Vec2 velocity_mps = math::Vec2::Zero();  // horizontal, world frame
};
// A vehicle's sphere, as another vehicle's beams meet it.
MovingSphere sphere_of(const VehicleSample& vehicle, double radius_m);
struct SphereHit {
  std::size_t sphere = 0;  // its index in the list
  double range_m = 0.0;    // from the ray's origin to where it enters the sphere
};
// The first sphere a ray meets within [min_range_m, max_range_m], if any; `direction` is a unit
// vector. An origin inside a sphere meets it at min_range_m.
std::optional<SphereHit> cast_spheres(const std::vector<MovingSphere>& spheres,
                                      const math::Vec3& origin, const math::Vec3& direction,
                                      double min_range_m, double max_range_m);

// The nearest walker to a point at time_s: which one (the first of equals) and the distance from
// the point to its surface (negative inside it); nullopt without walkers. The cylinders' tops
// count: above a walker, the distance is to its top.
struct NearestWalker {
  std::size_t walker = 0;  // its index in the world
  double distance_m = 0.0;
};
std::optional<NearestWalker> nearest_walker(const std::vector<WalkerSample>& walkers,
                                            const math::Vec3& point);
std::optional<NearestWalker> nearest_walker(const std::vector<WalkerPath>& walkers, double time_s,
                                            const math::Vec3& point);
// nearest_walker's distance alone.
std::optional<double> walker_clearance(const std::vector<WalkerSample>& walkers,
                                       const math::Vec3& point);
std::optional<double> walker_clearance(const std::vector<WalkerPath>& walkers, double time_s,
                                       const math::Vec3& point);

}  // namespace uav
