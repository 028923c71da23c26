// The planned target of scenarios 2-4 (report sections 3.5-3.7): a person who walks from
// target.start to target.goal around the obstacles of the map.
//
//   plan_path   RRT-Connect (OMPL) in the plane, for a disc of the target's radius against the
//               occupied voxels of a person's height; the first solution is shortened by
//               deterministic line-of-sight shortcuts and its corners are rounded by quadratic
//               Bezier curves (section 3.7), each checked against the map again.
//   PathWalker  moves the person along the result at constant speed, heading tangent to the path
//               (section 3.7); a pure function of time, like the scripted walker.
//
// Collision model: a voxel blocks the target when it is occupied and its centre lies at a height
// in [0, kPersonHeight_m]. Its horizontal footprint is the voxel's full square (not only the
// centre), so a disc of radius radius_m around (x, y) is free when every such square is at least
// radius_m away (touching is free). Motions are checked at points `step` apart with the disc
// inflated to sqrt(radius^2 + (step/2)^2), so the whole segment between them keeps radius_m too.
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
#include <utility>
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

// [m] The walker's heading averages the path's direction over +-kTangentHalfArc_m of arc.
constexpr double kTangentHalfArc_m = 0.1;

// A planning problem that cannot be solved or is ill-posed; the message says which and why.
class PlanError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct PlannedPath {
  std::vector<math::Vec2> waypoints;  // RRT-Connect's raw first solution, world x, y
  std::vector<math::Vec2> shortened;  // after the shortcuts: the corners that get rounded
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
//   2. Shortcuts: the shortest chain of straight segments that keep the radius of clearance,
//      through points of the raw solution in path order (its waypoints and points every 0.5 m
//      along its segments); exhaustive over those points, so deterministic.
//   3. Corner rounding with strength s = config.bezier_strength (as CoppeliaSim's
//      getPathInterpolatedConfig with type quadraticBezier): the corner at waypoint P_i becomes
//      the quadratic Bezier from A = P_i - s (P_i - P_{i-1}) to B = P_i + s (P_{i+1} - P_i) with
//      control point P_i; the straight parts between corners stay. s <= 0.5 keeps neighbouring
//      curves apart. A curve that comes closer than the radius to an obstacle is tried again at
//      s/2, s/4 and s/8 and, when those hit too, the corner stays sharp (straight_corners counts
//      them; the path then runs through the waypoint, on checked segments). s = 0: no rounding.
// Throws PlanError when the config is invalid, start or goal lies outside the bounds or within
// the radius of an occupied voxel (naming which, with coordinates and radius), or when RRT-Connect
// finds no path within plan_time_s ("no path from (x, y) to (x, y) within T s").
// While it runs, OMPL's own log is limited to warnings and errors (restored afterwards); OMPL's
// log level is process-wide, so plan_path is not meant to run in several threads at once.
PlannedPath plan_path(const octomap::OcTree& map, const TargetConfig& config);

// Walks a dense polyline (PlannedPath::smoothed) at constant speed along its arc length.
//   before start_delay_s  stands at the first point, heading along the path, velocity 0;
//   walking               position interpolated at arc length speed * (t - start_delay_s);
//                         yaw = direction of the polyline's unit tangent averaged over
//                         +-kTangentHalfArc_m of arc with triangular weights (the tangent of a
//                         dense polyline jumps at every vertex; the average turns smoothly, which a
//                         controller's feed-forward needs), velocity = speed along it, yaw_rate =
//                         speed times the exact arc-length derivative of that yaw (continuous);
//   at and after the end  last point, last heading, velocity 0, yaw_rate 0, finished = true.
// tick is left for the caller; time_s and path_length_m (arc walked) are filled in.
// The walker's braking at the goal [m/s^2]: a person slows down over the last ~0.6 m.
constexpr double kStopDecel_mps2 = 0.5;

class PathWalker {
 public:
  // Throws std::invalid_argument on an empty path, or a negative speed or delay.
  PathWalker(std::vector<math::Vec2> smoothed, double speed_mps, double start_delay_s);

  TargetSample at(double time_s) const;
  double length_m() const { return arc_m_.back(); }

 private:
  math::Vec2 point_at(double arc_m) const;     // clamped to the path
  std::size_t segment_at(double arc_m) const;  // index k with arc_m_[k] <= arc_m < arc_m_[k+1]
  // The path continued straight beyond its ends (so the heading there is the end direction), and
  // the integral of that position over arc length from 0.
  math::Vec2 extended_point_at(double arc_m) const;
  math::Vec2 integral_at(double arc_m) const;
  // A vector along the smoothed tangent at arc_m (see at()) and its derivative over arc length.
  std::pair<math::Vec2, math::Vec2> tangent_at(double arc_m) const;

  std::vector<math::Vec2> points_;      // consecutive duplicates removed
  std::vector<double> arc_m_;           // arc length at each point
  std::vector<math::Vec2> integral_m_;  // integral of position over arc length, at each point
  math::Vec2 first_direction_ = math::Vec2::UnitX(), last_direction_ = math::Vec2::UnitX();
  double speed_mps_;
  double start_delay_s_;
};

}  // namespace uav::target
