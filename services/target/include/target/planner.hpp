// The planned target of scenarios 2-4 (report sections 3.5-3.7): a person who walks from
// target.start to target.goal around the obstacles of the map.
//
//   plan_path   RRT-Connect (OMPL) in the plane, for a disc of the target's radius against the
//               occupied voxels of a person's height; the first solution is shortened by
//               deterministic line-of-sight pruning and its corners are rounded by quadratic Bezier
//               curves (section 3.7), each checked against the map again.
//   PathWalker  moves the person along the result at constant speed, heading tangent to the path
//               (section 3.7); a pure function of time, like the scripted walker.
//
// Collision model: a voxel blocks the target when it is occupied and its centre lies at a height
// in [0, kPersonHeight_m]. Its horizontal footprint is the voxel's full square (not only the
// centre), so a disc of radius radius_m around (x, y) is free when every such square is at least
// radius_m away. Motions are checked at discrete points; the disc used there is inflated by the
// sagitta of the checking step, so the continuous segment keeps radius_m of clearance as well.
// Unknown space is free: the map holds the obstacles, nothing else.
//
// Determinism (section 3.6: a fixed seed makes runs repeatable): the path depends on config.seed
// and the map only, whichever plan_path call of the process it is. OMPL seeds its process-wide
// generator once (ompl::RNG::setSeed works only before OMPL's first random number generator
// exists), so plan_path calls setSeed(config.seed) on its first call only and, on every call,
// also gives the planner's state sampler its own generator seeded with config.seed. RRT-Connect
// stops at its first solution and nothing after it depends on the clock.
#pragma once

#include <octomap/OcTree.h>

#include <cstddef>
#include <stdexcept>
#include <vector>

#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::target {

// [m] A person's height: occupied voxels with centres in [0, kPersonHeight_m] block the target;
// anything higher (a beam, a canopy) is walked under, anything below ground is the floor.
constexpr double kPersonHeight_m = 2.0;

// [m] Spacing of PlannedPath::smoothed along straight stretches (at most this along curves).
constexpr double kPathSpacing_m = 0.05;

// [m] Extra clearance the shortcuts prefer (see plan_path), so a rounded corner has room.
constexpr double kPreferredExtraClearance_m = 0.15;

// [m] The walker's heading is the direction of the chord over +-kTangentHalfArc_m of arc.
constexpr double kTangentHalfArc_m = 0.1;

// A planning problem that cannot be solved or is ill-posed; the message says which and why.
class PlanError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PlannedPath {
  std::vector<math::Vec2> waypoints;  // RRT-Connect's raw first solution, world x, y
  std::vector<math::Vec2> shortened;  // the waypoints after line-of-sight pruning
  std::vector<math::Vec2> smoothed;   // dense (kPathSpacing_m), Bezier-rounded corners
  double length_m = 0.0;              // arc length of `smoothed`
  std::size_t straight_corners = 0;   // corners left sharp: every Bezier there hit an obstacle
};

// Plans a path from config.start_m to config.goal_m inside config.bounds_m (the target's centre
// stays inside; obstacles just outside still count) for a target of radius config.radius_m.
//
// Steps, all deterministic for a given seed:
//   1. RRT-Connect on RealVectorStateSpace(2), motions checked every radius/4 (OMPL's discrete
//      motion validator), stopping at the first solution or after config.plan_time_s.
//   2. Greedy line-of-sight pruning: from each kept waypoint jump to the farthest later waypoint
//      whose straight segment keeps radius + kPreferredExtraClearance_m of clearance; when there
//      is none, to the farthest one with radius of clearance (the next waypoint always is).
//   3. Corner rounding with strength s = config.bezier_strength (as CoppeliaSim's
//      getPathInterpolatedConfig with type quadraticBezier): the corner at waypoint P_i becomes
//      the quadratic Bezier from A = P_i - s (P_i - P_{i-1}) to B = P_i + s (P_{i+1} - P_i) with
//      control point P_i; the straight parts between corners stay. s <= 0.5 keeps neighbouring
//      curves apart. A curve that comes closer than the radius to an obstacle is tried again at
//      s/2 and s/4 and, when those hit too, the corner stays sharp (straight_corners counts them).
// Throws PlanError when the config is invalid, start or goal lies outside the bounds or within
// the radius of an occupied voxel (naming which, with coordinates and radius), or when RRT-Connect
// finds no path within plan_time_s ("no path from (x, y) to (x, y) within T s").
PlannedPath plan_path(const octomap::OcTree& map, const TargetConfig& config);

// Walks a dense polyline (PlannedPath::smoothed) at constant speed along its arc length.
//   before start_delay_s  stands at the first point, heading along the path, velocity 0;
//   walking               position interpolated at arc length speed * (t - start_delay_s);
//                         yaw = direction of the chord over +-kTangentHalfArc_m of arc (a tangent
//                         smooth enough for a controller's feed-forward), velocity = speed along
//                         it, yaw_rate = speed times the exact arc-length derivative of that yaw;
//   at and after the end  last point, last heading, velocity 0, yaw_rate 0, finished = true.
// tick is left for the caller; time_s and path_length_m (arc walked) are filled in.
class PathWalker {
 public:
  // Throws std::invalid_argument on an empty path, or a negative speed or delay.
  PathWalker(std::vector<math::Vec2> smoothed, double speed_mps, double start_delay_s);

  TargetSample at(double time_s) const;
  double length_m() const { return arc_m_.back(); }

 private:
  math::Vec2 point_at(double arc_m) const;
  std::size_t segment_at(double arc_m) const;  // index k with arc_m_[k] <= arc_m < arc_m_[k+1]
  math::Vec2 chord_at(double arc_m) const;     // p(s + h) - p(s - h), clamped to the path
  double heading_rate_at(double arc_m) const;  // d(yaw)/d(arc) of the chord's direction

  std::vector<math::Vec2> points_;  // consecutive duplicates removed
  std::vector<double> arc_m_;       // arc length at each point
  double speed_mps_;
  double start_delay_s_;
};

}  // namespace uav::target
