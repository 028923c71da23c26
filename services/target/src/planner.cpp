#include "target/planner.hpp"

#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

namespace uav::target {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

// Above this many cells the footprint grid would not fit in memory comfortably (a map and bounds
// tens of kilometres wide at centimetre resolution); such a problem is refused, not swapped.
constexpr std::size_t kMaxGridCells = std::size_t{1} << 26;

// Added to every inflated radius so that rounding cannot turn "clearance exactly r" into a
// collision when the path is checked again by someone else.
constexpr double kClearanceEpsilon_m = 1e-6;

// [m] Spacing of the candidate points along the raw solution that shortcuts may start or end at.
constexpr double kShortcutSpacing_m = 0.5;

// A corner's Bezier is tried at strengths s, s/2, s/4, s/8 before the corner is left sharp.
constexpr int kBezierAttempts = 4;

std::string format_point(const math::Vec2& p) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "(%.2f, %.2f)", p.x(), p.y());
  return buffer;
}

std::string format_number(double value, const char* format) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, format, value);
  return buffer;
}

// The horizontal footprint of the occupied voxels in the person's height band: a grid on the
// map's own voxel lattice (cell (i, j) is the square [i res, (i+1) res) x [j res, (j+1) res), the
// footprint of the voxels with that x, y key), plus a summed-area table so that a disc far from
// any obstacle is cleared with four lookups.
class Footprint {
 public:
  // Covers `bounds` (xmin, xmax, ymin, ymax) grown by reach_m, where the discs can touch.
  Footprint(const octomap::OcTree& map, const std::array<double, 4>& bounds, double reach_m)
      : resolution_(map.getResolution()) {
    const long lo_x = cell_index(bounds[0] - reach_m), hi_x = cell_index(bounds[1] + reach_m);
    const long lo_y = cell_index(bounds[2] - reach_m), hi_y = cell_index(bounds[3] + reach_m);
    // Collect the occupied cells first: the grid then only spans the part of the bounds that has
    // obstacles (an empty or far-away map costs nothing).
    std::vector<std::pair<long, long>> cells;
    for (auto it = map.begin_leafs(), end = map.end_leafs(); it != end; ++it) {
      if (!map.isNodeOccupied(*it)) continue;
      // A pruned leaf is a cube of n x n x n voxels; expand it on the voxel lattice.
      const double size = it.getSize();
      const long n = std::max(1L, std::lround(size / resolution_));
      const octomap::point3d centre = it.getCoordinate();
      const double z0 = centre.z() - 0.5 * size;
      // Voxel m (0..n-1) of the column has its centre at z0 + (m + 0.5) res.
      const long m_lo = std::max(0L, static_cast<long>(std::ceil(-z0 / resolution_ - 0.5 - 1e-9)));
      const long m_hi = std::min(
          n - 1, static_cast<long>(std::floor((kPersonHeight_m - z0) / resolution_ - 0.5 + 1e-9)));
      if (m_lo > m_hi) continue;
      const long i0 = std::lround((centre.x() - 0.5 * size) / resolution_);
      const long j0 = std::lround((centre.y() - 0.5 * size) / resolution_);
      for (long i = std::max(i0, lo_x); i <= std::min(i0 + n - 1, hi_x); ++i) {
        for (long j = std::max(j0, lo_y); j <= std::min(j0 + n - 1, hi_y); ++j) {
          cells.emplace_back(i, j);
        }
      }
    }
    if (cells.empty()) return;
    long min_i = cells[0].first, max_i = min_i, min_j = cells[0].second, max_j = min_j;
    for (const auto& [i, j] : cells) {
      min_i = std::min(min_i, i);
      max_i = std::max(max_i, i);
      min_j = std::min(min_j, j);
      max_j = std::max(max_j, j);
    }
    origin_i_ = min_i;
    origin_j_ = min_j;
    size_i_ = max_i - min_i + 1;
    size_j_ = max_j - min_j + 1;
    if (static_cast<std::size_t>(size_i_) * static_cast<std::size_t>(size_j_) > kMaxGridCells) {
      throw PlanError("the obstacles inside the planning bounds span " + std::to_string(size_i_) +
                      " x " + std::to_string(size_j_) +
                      " voxels: too large a grid; shrink target.bounds");
    }
    occupied_.assign(static_cast<std::size_t>(size_i_ * size_j_), 0);
    for (const auto& [i, j] : cells) occupied_[flat(i - origin_i_, j - origin_j_)] = 1;
    // prefix_(a, b) = number of occupied cells with local i < a and j < b.
    prefix_.assign(static_cast<std::size_t>((size_i_ + 1) * (size_j_ + 1)), 0);
    for (long a = 1; a <= size_i_; ++a) {
      for (long b = 1; b <= size_j_; ++b) {
        prefix_[prefix_index(a, b)] =
            occupied_[flat(a - 1, b - 1)] + prefix_[prefix_index(a - 1, b)] +
            prefix_[prefix_index(a, b - 1)] - prefix_[prefix_index(a - 1, b - 1)];
      }
    }
  }

  // True when every occupied square is at least `radius` from p (touching is free).
  bool disc_free(const math::Vec2& p, double radius) const {
    if (occupied_.empty()) return true;
    // Squares that can reach the disc: those meeting its bounding box.
    const long lo_i = std::max(cell_index(p.x() - radius) - origin_i_, 0L);
    const long hi_i = std::min(cell_index(p.x() + radius) - origin_i_, size_i_ - 1);
    const long lo_j = std::max(cell_index(p.y() - radius) - origin_j_, 0L);
    const long hi_j = std::min(cell_index(p.y() + radius) - origin_j_, size_j_ - 1);
    if (lo_i > hi_i || lo_j > hi_j) return true;
    const std::int32_t count =
        prefix_[prefix_index(hi_i + 1, hi_j + 1)] - prefix_[prefix_index(lo_i, hi_j + 1)] -
        prefix_[prefix_index(hi_i + 1, lo_j)] + prefix_[prefix_index(lo_i, lo_j)];
    if (count == 0) return true;
    const double radius_squared = radius * radius;
    for (long i = lo_i; i <= hi_i; ++i) {
      const double x_lo = static_cast<double>(i + origin_i_) * resolution_;
      const double dx = std::max({x_lo - p.x(), 0.0, p.x() - (x_lo + resolution_)});
      for (long j = lo_j; j <= hi_j; ++j) {
        if (!occupied_[flat(i, j)]) continue;
        const double y_lo = static_cast<double>(j + origin_j_) * resolution_;
        const double dy = std::max({y_lo - p.y(), 0.0, p.y() - (y_lo + resolution_)});
        if (dx * dx + dy * dy < radius_squared) return false;
      }
    }
    return true;
  }

 private:
  long cell_index(double coordinate) const {
    return static_cast<long>(std::floor(coordinate / resolution_));
  }
  std::size_t flat(long i, long j) const { return static_cast<std::size_t>(i * size_j_ + j); }
  std::size_t prefix_index(long a, long b) const {
    return static_cast<std::size_t>(a * (size_j_ + 1) + b);
  }

  double resolution_;
  long origin_i_ = 0, origin_j_ = 0;  // cell index of local cell (0, 0)
  long size_i_ = 0, size_j_ = 0;
  std::vector<std::uint8_t> occupied_;
  std::vector<std::int32_t> prefix_;
};

// Clearance checks for the target's disc. A segment is checked at points at most step_m apart
// with the disc inflated to sqrt(c^2 + (step/2)^2): an obstacle closer than c to a point between
// two checked points would lie within the inflated radius of one of them (the chord of the
// inflated disc through that point is longer than step), so the whole segment keeps clearance c.
class ClearanceChecker {
 public:
  ClearanceChecker(const Footprint& footprint, double radius_m)
      : footprint_(footprint), radius_m_(radius_m), step_m_(radius_m / 4.0) {}

  double step_m() const { return step_m_; }
  double radius_m() const { return radius_m_; }

  // The radius a discrete check at step_m spacing uses for continuous clearance `clearance_m`.
  double inflated(double clearance_m) const {
    return std::sqrt(clearance_m * clearance_m + 0.25 * step_m_ * step_m_) + kClearanceEpsilon_m;
  }

  bool point_free(const math::Vec2& p) const {
    return footprint_.disc_free(p, inflated(radius_m_));
  }

  bool segment_free(const math::Vec2& a, const math::Vec2& b, double clearance_m) const {
    const double radius = inflated(clearance_m);
    const double length = (b - a).norm();
    const long pieces = std::max(1L, static_cast<long>(std::ceil(length / step_m_)));
    for (long k = 0; k <= pieces; ++k) {
      const double t = static_cast<double>(k) / static_cast<double>(pieces);
      if (!footprint_.disc_free(a + t * (b - a), radius)) return false;
    }
    return true;
  }

  bool polyline_free(const std::vector<math::Vec2>& points) const {
    for (std::size_t k = 1; k < points.size(); ++k) {
      if (!segment_free(points[k - 1], points[k], radius_m_)) return false;
    }
    return true;
  }

 private:
  const Footprint& footprint_;
  double radius_m_;
  double step_m_;
};

// RRT-Connect's only source of randomness that shapes the path is its uniform state sampler: this
// one has its own generator, seeded with the plan's seed, so a second plan in the same process
// (after OMPL's process-wide seed is spent) is as repeatable as the first. (The nearest-neighbour
// structure draws random pivots too, but its queries are exact, so they do not change the path.)
class SeededSampler : public ob::RealVectorStateSampler {
 public:
  SeededSampler(const ob::StateSpace* space, std::uint32_t seed) : RealVectorStateSampler(space) {
    rng_.setLocalSeed(seed);
  }
};

// OMPL logs every plan at debug and info level to stderr; the caller reports the result itself,
// so only OMPL's warnings and errors are let through while a plan runs.
class QuietOmpl {
 public:
  QuietOmpl() : previous_(ompl::msg::getLogLevel()) {
    if (previous_ < ompl::msg::LOG_WARN) ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  }
  ~QuietOmpl() { ompl::msg::setLogLevel(previous_); }
  QuietOmpl(const QuietOmpl&) = delete;
  QuietOmpl& operator=(const QuietOmpl&) = delete;

 private:
  ompl::msg::LogLevel previous_;
};

void seed_process_once(std::uint32_t seed) {
  static std::once_flag once;
  // OMPL refuses seed 0 (it would substitute 1 with a warning).
  std::call_once(once, [seed] { ompl::RNG::setSeed(seed == 0 ? 1 : seed); });
}

void validate(const TargetConfig& c) {
  const auto& b = c.bounds_m;
  for (double v : {b[0], b[1], b[2], b[3], c.start_m[0], c.start_m[1], c.goal_m[0], c.goal_m[1],
                   c.radius_m, c.plan_time_s, c.bezier_strength}) {
    if (!std::isfinite(v)) throw PlanError("target: a planner parameter is not a finite number");
  }
  if (b[0] >= b[1] || b[2] >= b[3]) {
    throw PlanError("target.bounds must be xmin < xmax, ymin < ymax");
  }
  if (c.radius_m <= 0.0) throw PlanError("target.radius must be positive");
  if (c.plan_time_s <= 0.0) throw PlanError("target.plan_time must be positive");
  if (c.bezier_strength < 0.0 || c.bezier_strength > 0.5) {
    throw PlanError("target.bezier_strength = " + format_number(c.bezier_strength, "%g") +
                    " must be in [0, 0.5]");
  }
}

void check_inside_bounds(const char* name, const math::Vec2& p, const TargetConfig& c) {
  const auto& b = c.bounds_m;
  if (p.x() >= b[0] && p.x() <= b[1] && p.y() >= b[2] && p.y() <= b[3]) return;
  throw PlanError(std::string(name) + " " + format_point(p) +
                  " is outside the planning bounds x in [" + format_number(b[0], "%g") + ", " +
                  format_number(b[1], "%g") + "], y in [" + format_number(b[2], "%g") + ", " +
                  format_number(b[3], "%g") + "] (target.bounds)");
}

void check_free(const char* name, const math::Vec2& p, const TargetConfig& c,
                const ClearanceChecker& checker) {
  if (checker.point_free(p)) return;
  throw PlanError(std::string(name) + " " + format_point(p) +
                  " is inside an obstacle: an occupied voxel lies within the target radius " +
                  format_number(c.radius_m, "%.2f") + " m");
}

// Step 2 of plan_path: the shortest chain of line-of-sight segments through candidate points on
// the raw solution (its waypoints and points every kShortcutSpacing_m along its segments), taken
// in path order. Exhaustive over the candidates, so deterministic and independent of time; a
// candidate pair is checked only when it could shorten the chain found so far.
std::vector<math::Vec2> shorten(const std::vector<math::Vec2>& raw,
                                const ClearanceChecker& checker) {
  std::vector<math::Vec2> nodes{raw.front()};
  for (std::size_t k = 1; k < raw.size(); ++k) {
    const math::Vec2 from = raw[k - 1], to = raw[k];
    const long pieces =
        std::max(1L, static_cast<long>(std::ceil((to - from).norm() / kShortcutSpacing_m)));
    for (long q = 1; q <= pieces; ++q) {
      nodes.push_back(from + (static_cast<double>(q) / static_cast<double>(pieces)) * (to - from));
    }
  }
  const std::size_t n = nodes.size();
  std::vector<double> best(n, std::numeric_limits<double>::infinity());
  std::vector<std::size_t> previous(n, 0);
  best[0] = 0.0;
  for (std::size_t j = 1; j < n; ++j) {
    // Consecutive nodes lie on one raw segment, which OMPL's motion validator accepted.
    best[j] = best[j - 1] + (nodes[j] - nodes[j - 1]).norm();
    previous[j] = j - 1;
    // From the nearest candidate back to the start; a tie goes to the earlier node, so points on
    // one straight line collapse into a single segment.
    for (std::size_t i = j - 1; i-- > 0;) {
      const double candidate = best[i] + (nodes[j] - nodes[i]).norm();
      if (candidate <= best[j] + 1e-9 &&
          checker.segment_free(nodes[i], nodes[j], checker.radius_m())) {
        best[j] = candidate;
        previous[j] = i;
      }
    }
  }
  std::vector<math::Vec2> out;
  for (std::size_t k = n - 1;; k = previous[k]) {
    out.push_back(nodes[k]);
    if (k == 0) break;
  }
  std::reverse(out.begin(), out.end());
  return out;
}

// Appends the points of segment (from, to] at most kPathSpacing_m apart (`from` by value: it is
// usually out.back(), which the appends move).
void append_straight(const math::Vec2 from, const math::Vec2& to, std::vector<math::Vec2>& out) {
  const double length = (to - from).norm();
  if (length < 1e-12) return;
  const long pieces = std::max(1L, static_cast<long>(std::ceil(length / kPathSpacing_m)));
  for (long k = 1; k <= pieces; ++k) {
    out.push_back(from + (static_cast<double>(k) / static_cast<double>(pieces)) * (to - from));
  }
}

// Points of the quadratic Bezier (a, control, b), a excluded, b included. |B'(t)| is linear in t,
// so it peaks at an end at 2 max(|control - a|, |b - control|): that many steps of kPathSpacing_m
// keep the points at most kPathSpacing_m apart.
std::vector<math::Vec2> bezier(const math::Vec2& a, const math::Vec2& control,
                               const math::Vec2& b) {
  const double fastest = 2.0 * std::max((control - a).norm(), (b - control).norm());
  const long steps = std::max(2L, static_cast<long>(std::ceil(fastest / kPathSpacing_m)));
  std::vector<math::Vec2> out;
  out.reserve(static_cast<std::size_t>(steps));
  for (long k = 1; k <= steps; ++k) {
    const double t = static_cast<double>(k) / static_cast<double>(steps);
    out.push_back((1.0 - t) * (1.0 - t) * a + 2.0 * t * (1.0 - t) * control + t * t * b);
  }
  return out;
}

// Step 3 of plan_path: the dense path with rounded corners (construction in the header).
std::vector<math::Vec2> round_corners(const std::vector<math::Vec2>& corners, double strength,
                                      const ClearanceChecker& checker,
                                      std::size_t& straight_corners) {
  std::vector<math::Vec2> out{corners.front()};
  for (std::size_t i = 1; i + 1 < corners.size(); ++i) {
    const math::Vec2& previous = corners[i - 1];
    const math::Vec2& corner = corners[i];
    const math::Vec2& next = corners[i + 1];
    bool rounded = false;
    // s, s/2, s/4, s/8: a gentler curve stays closer to the checked segments.
    for (int attempt = 0; attempt < kBezierAttempts && strength > 0.0 && !rounded; ++attempt) {
      const double s = strength / static_cast<double>(1 << attempt);
      const math::Vec2 a = corner - s * (corner - previous);
      const math::Vec2 b = corner + s * (next - corner);
      std::vector<math::Vec2> curve{a};
      const std::vector<math::Vec2> points = bezier(a, corner, b);
      curve.insert(curve.end(), points.begin(), points.end());
      if (!checker.polyline_free(curve)) continue;
      append_straight(out.back(), a, out);
      out.insert(out.end(), points.begin(), points.end());
      rounded = true;
    }
    if (!rounded) {
      // Straight corner: the path runs through the waypoint itself, on already checked segments.
      if (strength > 0.0) ++straight_corners;
      append_straight(out.back(), corner, out);
    }
  }
  append_straight(out.back(), corners.back(), out);
  return out;
}

}  // namespace

PlannedPath plan_path(const octomap::OcTree& map, const TargetConfig& config) {
  validate(config);
  const math::Vec2 start(config.start_m[0], config.start_m[1]);
  const math::Vec2 goal(config.goal_m[0], config.goal_m[1]);
  check_inside_bounds("start", start, config);
  check_inside_bounds("goal", goal, config);

  // The grid must reach as far as any checked disc: the radius inflated for the checking step
  // (well below 1.5 times), plus one voxel for the lattice rounding.
  const double reach = 1.5 * config.radius_m + map.getResolution();
  const Footprint footprint(map, config.bounds_m, reach);
  const ClearanceChecker checker(footprint, config.radius_m);
  check_free("start", start, config, checker);
  check_free("goal", goal, config, checker);

  PlannedPath result;
  if ((goal - start).norm() < 1e-9) {
    result.waypoints = result.shortened = result.smoothed = {start};
    return result;
  }

  const QuietOmpl quiet;
  seed_process_once(config.seed);
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, config.bounds_m[0]);
  bounds.setHigh(0, config.bounds_m[1]);
  bounds.setLow(1, config.bounds_m[2]);
  bounds.setHigh(1, config.bounds_m[3]);
  space->setBounds(bounds);
  const std::uint32_t seed = config.seed;
  space->setStateSamplerAllocator([seed](const ob::StateSpace* s) -> ob::StateSamplerPtr {
    return std::make_shared<SeededSampler>(s, seed);
  });

  auto si = std::make_shared<ob::SpaceInformation>(space);
  const ob::SpaceInformation* si_raw = si.get();
  si->setStateValidityChecker([&checker, si_raw](const ob::State* state) {
    const auto* xy = state->as<ob::RealVectorStateSpace::StateType>();
    return si_raw->satisfiesBounds(state) &&
           checker.point_free(math::Vec2(xy->values[0], xy->values[1]));
  });
  // The discrete motion validator checks every step_m along a motion (a fraction of the space's
  // extent, which is what OMPL takes), matching the inflation in ClearanceChecker.
  si->setStateValidityCheckingResolution(checker.step_m() / space->getMaximumExtent());
  si->setup();

  ob::ScopedState<ob::RealVectorStateSpace> start_state(space), goal_state(space);
  start_state[0] = start.x();
  start_state[1] = start.y();
  goal_state[0] = goal.x();
  goal_state[1] = goal.y();
  auto problem = std::make_shared<ob::ProblemDefinition>(si);
  problem->setStartAndGoalStates(start_state, goal_state);

  auto planner = std::make_shared<og::RRTConnect>(si);
  planner->setProblemDefinition(problem);
  planner->setup();
  const ob::PlannerStatus status =
      planner->solve(ob::timedPlannerTerminationCondition(config.plan_time_s));
  // RRT-Connect reports an approximate solution (a start-tree branch) on timeout: not a path.
  if (status != ob::PlannerStatus::EXACT_SOLUTION || !problem->hasExactSolution()) {
    throw PlanError("no path from " + format_point(start) + " to " + format_point(goal) +
                    " within " + format_number(config.plan_time_s, "%g") +
                    " s (RRT-Connect, target radius " + format_number(config.radius_m, "%.2f") +
                    " m)");
  }
  const ob::PathPtr solution = problem->getSolutionPath();
  for (const ob::State* state : solution->as<og::PathGeometric>()->getStates()) {
    const auto* xy = state->as<ob::RealVectorStateSpace::StateType>();
    result.waypoints.emplace_back(xy->values[0], xy->values[1]);
  }

  result.shortened = shorten(result.waypoints, checker);
  result.smoothed =
      round_corners(result.shortened, config.bezier_strength, checker, result.straight_corners);
  for (std::size_t k = 1; k < result.smoothed.size(); ++k) {
    result.length_m += (result.smoothed[k] - result.smoothed[k - 1]).norm();
  }
  return result;
}

PathWalker::PathWalker(std::vector<math::Vec2> smoothed, double speed_mps, double start_delay_s)
    : speed_mps_(speed_mps), start_delay_s_(start_delay_s) {
  if (smoothed.empty()) throw std::invalid_argument("PathWalker: empty path");
  if (!(speed_mps >= 0.0)) throw std::invalid_argument("PathWalker: negative speed");
  if (!(start_delay_s >= 0.0)) throw std::invalid_argument("PathWalker: negative start delay");
  points_.push_back(smoothed.front());
  arc_m_.push_back(0.0);
  integral_m_.push_back(math::Vec2::Zero());
  for (const math::Vec2& p : smoothed) {
    const double step = (p - points_.back()).norm();
    if (step < 1e-9) continue;  // a zero-length segment has no direction
    integral_m_.push_back(integral_m_.back() + (0.5 * step) * (points_.back() + p));
    points_.push_back(p);
    arc_m_.push_back(arc_m_.back() + step);
  }
  if (points_.size() >= 2) {
    first_direction_ = (points_[1] - points_[0]) / arc_m_[1];
    const std::size_t n = points_.size();
    last_direction_ = (points_[n - 1] - points_[n - 2]) / (arc_m_[n - 1] - arc_m_[n - 2]);
  }
}

std::size_t PathWalker::segment_at(double arc_m) const {
  const auto upper = std::upper_bound(arc_m_.begin(), arc_m_.end(), arc_m);
  const auto k = static_cast<std::size_t>(std::max<std::ptrdiff_t>(upper - arc_m_.begin() - 1, 0));
  return std::min(k, points_.size() - 2);
}

math::Vec2 PathWalker::point_at(double arc_m) const {
  if (points_.size() < 2) return points_.front();
  const double s = std::clamp(arc_m, 0.0, length_m());
  const std::size_t k = segment_at(s);
  const double f = (s - arc_m_[k]) / (arc_m_[k + 1] - arc_m_[k]);
  return points_[k] + f * (points_[k + 1] - points_[k]);
}

math::Vec2 PathWalker::extended_point_at(double arc_m) const {
  if (arc_m < 0.0) return points_.front() + arc_m * first_direction_;
  if (arc_m > length_m()) return points_.back() + (arc_m - length_m()) * last_direction_;
  return point_at(arc_m);
}

math::Vec2 PathWalker::integral_at(double arc_m) const {
  if (arc_m < 0.0) return arc_m * points_.front() + 0.5 * arc_m * arc_m * first_direction_;
  if (arc_m > length_m()) {
    const double beyond = arc_m - length_m();
    return integral_m_.back() + beyond * points_.back() + 0.5 * beyond * beyond * last_direction_;
  }
  const std::size_t k = segment_at(arc_m);
  const double along = arc_m - arc_m_[k];
  const double length = arc_m_[k + 1] - arc_m_[k];
  return integral_m_[k] + along * points_[k] +
         (0.5 * along * along / length) * (points_[k + 1] - points_[k]);
}

std::pair<math::Vec2, math::Vec2> PathWalker::tangent_at(double arc_m) const {
  if (points_.size() < 2) return {math::Vec2::UnitX(), math::Vec2::Zero()};
  const double h = kTangentHalfArc_m;
  // The unit tangent of the polyline, averaged with triangular weights over s +- h, is
  // proportional to Q(s + h) - 2 Q(s) + Q(s - h), Q the integral of position over arc length;
  // its derivative is P(s + h) - 2 P(s) + P(s - h), continuous in s.
  const math::Vec2 tangent =
      integral_at(arc_m + h) - 2.0 * integral_at(arc_m) + integral_at(arc_m - h);
  const math::Vec2 derivative =
      extended_point_at(arc_m + h) - 2.0 * extended_point_at(arc_m) + extended_point_at(arc_m - h);
  return {tangent, derivative};
}

TargetSample PathWalker::at(double time_s) const {
  TargetSample out;
  out.time_s = time_s;
  const bool started = time_s >= start_delay_s_;
  // A person does not stop dead: constant speed, then a braking ramp of kStopDecel_mps2 that
  // ends exactly at the goal.
  const double length = length_m();
  const double cruise = std::min(speed_mps_, std::sqrt(2.0 * kStopDecel_mps2 * length));
  const double brake_at = length - cruise * cruise / (2.0 * kStopDecel_mps2);
  const double walking = std::max(0.0, time_s - start_delay_s_);
  const double brake_time = cruise > 0.0 ? brake_at / cruise : 0.0;
  double s = 0.0, speed = 0.0;
  bool finished = false;
  if (cruise <= 0.0) {
    finished = started;
  } else if (walking <= brake_time) {
    s = cruise * walking;
    speed = cruise;
  } else {
    const double stop_time = cruise / kStopDecel_mps2;
    const double braking = walking - brake_time;
    // 1 ns of slack so the arrival time itself counts as arrived despite rounding.
    finished = braking >= stop_time - 1e-9;
    if (finished) {
      s = length;
    } else {
      s = std::min(length, brake_at + cruise * braking - 0.5 * kStopDecel_mps2 * braking * braking);
      speed = cruise - kStopDecel_mps2 * braking;
    }
  }
  const math::Vec2 p = point_at(s);
  out.position_m = math::Vec3(p.x(), p.y(), 0.0);
  const auto [tangent, derivative] = tangent_at(s);
  // Heading tangent to the path (report section 3.7: atan2 of the direction of motion).
  out.yaw_rad = std::atan2(tangent.y(), tangent.x());
  if (started && !finished && speed > 0.0) {
    const math::Vec2 v = speed * tangent.normalized();
    out.velocity_mps = math::Vec3(v.x(), v.y(), 0.0);
    // d(atan2(c_y, c_x))/ds = (c x dc/ds) / |c|^2, times ds/dt = speed.
    out.yaw_rate_radps = speed * (tangent.x() * derivative.y() - tangent.y() * derivative.x()) /
                         tangent.squaredNorm();
  }
  out.path_length_m = s;
  out.finished = finished;
  return out;
}

}  // namespace uav::target
