#include "uav/walkers.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace uav {
namespace {

constexpr int kRandomPoints = 256;

double unit_uniform(std::mt19937& g) {
  return (static_cast<double>(g() & 0xffffffffu) + 0.5) / 4294967296.0;
}

}  // namespace

WalkerPath::WalkerPath(const Walker& walker) : walker_(walker) {
  for (const auto& p : walker.waypoints_m) points_.emplace_back(p[0], p[1]);
  if (points_.empty()) points_.emplace_back(0.0, 0.0);
  if (walker.mode == Walker::Mode::kRandom) {
    std::mt19937 g(walker.seed);
    const auto& b = walker.bounds_m;
    points_.resize(1);
    for (int i = 0; i < kRandomPoints; ++i) {
      const double x = b[0] + (b[1] - b[0]) * unit_uniform(g);
      const double y = b[2] + (b[3] - b[2]) * unit_uniform(g);
      points_.emplace_back(x, y);
    }
  }
  if (walker.mode != Walker::Mode::kBackAndForth && points_.size() > 1) {
    points_.push_back(points_.front());  // closed: on from the last point to the first
  }
  arc_.push_back(0.0);
  for (std::size_t i = 1; i < points_.size(); ++i) {
    arc_.push_back(arc_.back() + (points_[i] - points_[i - 1]).norm());
  }
}

WalkerState WalkerPath::at(double time_s) const {
  WalkerState s;
  s.position_m = points_.front();
  const double total = arc_.back();
  if (!(total > 0.0) || !(walker_.speed_mps > 0.0) || time_s <= walker_.start_s) return s;
  double d = (time_s - walker_.start_s) * walker_.speed_mps;
  double sign = 1.0;
  if (walker_.mode == Walker::Mode::kBackAndForth) {
    d = std::fmod(d, 2.0 * total);
    if (d > total) {
      d = 2.0 * total - d;  // on the way back
      sign = -1.0;
    }
  } else {
    d = std::fmod(d, total);
  }
  const auto it = std::upper_bound(arc_.begin(), arc_.end(), d);
  std::size_t i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - arc_.begin(), 1)) - 1;
  i = std::min(i, points_.size() - 2);
  const double len = arc_[i + 1] - arc_[i];
  const math::Vec2 dir =
      len > 0.0 ? math::Vec2((points_[i + 1] - points_[i]) / len) : math::Vec2::Zero();
  s.position_m = points_[i] + (d - arc_[i]) * dir;
  s.velocity_mps = sign * walker_.speed_mps * dir;
  return s;
}

std::vector<WalkerPath> walker_paths(const WorldConfig& world) {
  std::vector<WalkerPath> out;
  out.reserve(world.walkers.size());
  for (const Walker& w : world.walkers) out.emplace_back(w);
  return out;
}

std::vector<WalkerSample> walkers_at(const std::vector<WalkerPath>& paths, double time_s) {
  std::vector<WalkerSample> out;
  out.reserve(paths.size());
  for (const WalkerPath& p : paths) {
    const WalkerState st = p.at(time_s);
    out.push_back({st.position_m, st.velocity_mps, p.walker().radius_m, p.walker().height_m});
  }
  return out;
}

MovingSphere sphere_of(const VehicleSample& vehicle, double radius_m) {
  return {vehicle.position_m, radius_m, vehicle.velocity_mps.head<2>()};
}

std::optional<SphereHit> cast_spheres(const std::vector<MovingSphere>& spheres,
                                      const math::Vec3& origin, const math::Vec3& direction,
                                      double min_range_m, double max_range_m) {
  std::optional<SphereHit> best;
  for (std::size_t i = 0; i < spheres.size(); ++i) {
    // |o + t d - c|^2 = r^2 with |d| = 1: t = -b -+ sqrt(b^2 - c).
    const math::Vec3 o = origin - spheres[i].centre_m;
    const double b = o.dot(direction);
    const double c = o.squaredNorm() - spheres[i].radius_m * spheres[i].radius_m;
    const double disc = b * b - c;
    if (disc < 0.0) continue;
    const double root = std::sqrt(disc);
    const double enter = std::max(-b - root, min_range_m);
    if (enter > -b + root || enter > max_range_m) continue;
    if (!best || enter < best->range_m) best = SphereHit{i, enter};
  }
  return best;
}

std::optional<WalkerHit> cast_walkers(const std::vector<WalkerSample>& walkers,
                                      const math::Vec3& origin, const math::Vec3& direction,
                                      double min_range_m, double max_range_m) {
  std::optional<WalkerHit> best;
  for (std::size_t i = 0; i < walkers.size(); ++i) {
    const WalkerSample& w = walkers[i];
    const WalkerState st{w.position_m, w.velocity_mps};
    // The ray's horizontal part against the circle, then the height of the entry point.
    const math::Vec2 o(origin.x() - st.position_m.x(), origin.y() - st.position_m.y());
    const math::Vec2 d(direction.x(), direction.y());
    const double a = d.squaredNorm();
    const double b = o.dot(d);
    const double c = o.squaredNorm() - w.radius_m * w.radius_m;
    double t_in = 0.0, t_out = 0.0;
    if (a < 1e-12) {
      if (c > 0.0) continue;  // vertical ray outside the circle
      t_in = -std::numeric_limits<double>::infinity();
      t_out = std::numeric_limits<double>::infinity();
    } else {
      const double disc = b * b - a * c;
      if (disc < 0.0) continue;
      const double root = std::sqrt(disc);
      t_in = (-b - root) / a;
      t_out = (-b + root) / a;
    }
    // The slab 0 <= z <= height.
    double z_in = -std::numeric_limits<double>::infinity();
    double z_out = std::numeric_limits<double>::infinity();
    if (std::abs(direction.z()) > 1e-12) {
      const double t0 = (0.0 - origin.z()) / direction.z();
      const double t1 = (w.height_m - origin.z()) / direction.z();
      z_in = std::min(t0, t1);
      z_out = std::max(t0, t1);
    } else if (origin.z() < 0.0 || origin.z() > w.height_m) {
      continue;
    }
    const double enter = std::max({t_in, z_in, min_range_m});
    const double leave = std::min(t_out, z_out);
    if (enter > leave || enter > max_range_m) continue;
    if (!best || enter < best->range_m) best = WalkerHit{i, enter, st};
  }
  return best;
}

std::optional<WalkerHit> cast_walkers(const std::vector<WalkerPath>& walkers, double time_s,
                                      const math::Vec3& origin, const math::Vec3& direction,
                                      double min_range_m, double max_range_m) {
  return cast_walkers(walkers_at(walkers, time_s), origin, direction, min_range_m, max_range_m);
}

std::optional<NearestWalker> nearest_walker(const std::vector<WalkerSample>& walkers,
                                            const math::Vec3& point) {
  std::optional<NearestWalker> best;
  for (std::size_t i = 0; i < walkers.size(); ++i) {
    const WalkerSample& w = walkers[i];
    const double radial =
        math::Vec2(point.x() - w.position_m.x(), point.y() - w.position_m.y()).norm() - w.radius_m;
    const double above = point.z() - w.height_m;
    double d;
    if (above <= 0.0) {
      d = radial;  // beside it (inside: the larger of the two negative depths)
      if (radial < 0.0) d = std::max(radial, above);
    } else {
      d = radial <= 0.0 ? above : std::hypot(radial, above);
    }
    if (!best || d < best->distance_m) best = NearestWalker{i, d};
  }
  return best;
}

std::optional<NearestWalker> nearest_walker(const std::vector<WalkerPath>& walkers, double time_s,
                                            const math::Vec3& point) {
  return nearest_walker(walkers_at(walkers, time_s), point);
}

std::optional<double> walker_clearance(const std::vector<WalkerSample>& walkers,
                                       const math::Vec3& point) {
  const std::optional<NearestWalker> n = nearest_walker(walkers, point);
  if (!n) return std::nullopt;
  return n->distance_m;
}

std::optional<double> walker_clearance(const std::vector<WalkerPath>& walkers, double time_s,
                                       const math::Vec3& point) {
  return walker_clearance(walkers_at(walkers, time_s), point);
}

}  // namespace uav
