// The scripted target of scenario 1 (report section 5.1): a person walking a straight line or a
// sine at constant speed along the path, heading tangent to the motion. A pure function of time,
// so a lockstep run is deterministic and a restarted service picks up where the old one was.
#pragma once

#include <vector>

#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::target {

class ScriptedTarget {
 public:
  // max_arc_m: the longest walk a run needs (the sine's arc-length table covers it).
  explicit ScriptedTarget(const TargetConfig& config, double max_arc_m = 2000.0);

  // The target at simulation time t [s] (tick and time_s are left for the caller).
  TargetSample at(double time_s) const;

  // Points along the path, every `spacing_m`, up to arc length `length_m` (for target/path).
  std::vector<math::Vec2> path(double length_m, double spacing_m) const;

 private:
  // Along-track coordinate u [m] (distance along the heading) at arc length s [m].
  double along_at_arc(double s) const;
  math::Vec2 point_at_along(double u) const;  // world x, y
  double lateral_slope(double u) const;       // dy/du of the local curve
  double lateral_curvature(double u) const;   // d2y/du2

  TargetConfig config_;
  double max_arc_m_;
  double arc_step_m_ = 0.01;
  std::vector<double> along_of_arc_;  // u at s = i * arc_step_m_ (sine only)
};

}  // namespace uav::target
