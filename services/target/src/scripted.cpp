#include "target/scripted.hpp"

#include <cmath>

namespace uav::target {
ScriptedTarget::ScriptedTarget(const TargetConfig& config, double max_arc_m)
    : config_(config), max_arc_m_(max_arc_m) {
  if (config_.kind != TargetKind::kSine) return;
  // Arc length of a sine has no closed form: tabulate u(s) once (trapezoidal in u, fine steps),
  // so the person walks at exactly `speed` along the curve, not along x.
  const std::size_t n = static_cast<std::size_t>(max_arc_m_ / arc_step_m_) + 2;
  along_of_arc_.reserve(n);
  along_of_arc_.push_back(0.0);
  double u = 0.0, s = 0.0;
  const double du = arc_step_m_ / 20.0;
  auto ds_du = [this](double x) { return std::sqrt(1.0 + std::pow(lateral_slope(x), 2)); };
  while (along_of_arc_.size() < n) {
    const double next_s = s + 0.5 * du * (ds_du(u) + ds_du(u + du));
    while (along_of_arc_.size() < n) {
      const double target_s = static_cast<double>(along_of_arc_.size()) * arc_step_m_;
      if (next_s < target_s) break;
      along_of_arc_.push_back(u + du * (target_s - s) / (next_s - s));
    }
    s = next_s;
    u += du;
  }
}

double ScriptedTarget::lateral_slope(double u) const {
  if (config_.kind != TargetKind::kSine) return 0.0;
  const double k = 2.0 * math::kPi / config_.wavelength_m;
  return config_.amplitude_m * k * std::cos(k * u);
}

double ScriptedTarget::lateral_curvature(double u) const {
  if (config_.kind != TargetKind::kSine) return 0.0;
  const double k = 2.0 * math::kPi / config_.wavelength_m;
  return -config_.amplitude_m * k * k * std::sin(k * u);
}

double ScriptedTarget::along_at_arc(double s) const {
  if (config_.kind != TargetKind::kSine) return s;
  // Beyond the table (longer than any run asked for) the walk continues along the heading.
  const double i = std::min(s, max_arc_m_) / arc_step_m_;
  const std::size_t lo = std::min(static_cast<std::size_t>(i), along_of_arc_.size() - 2);
  const double f = i - static_cast<double>(lo);
  return along_of_arc_[lo] + f * (along_of_arc_[lo + 1] - along_of_arc_[lo]);
}

math::Vec2 ScriptedTarget::point_at_along(double u) const {
  double lateral = 0.0;
  if (config_.kind == TargetKind::kSine) {
    lateral = config_.amplitude_m * std::sin(2.0 * math::kPi * u / config_.wavelength_m);
  }
  return math::Vec2(config_.start_m[0], config_.start_m[1]) +
         math::heading_to_world(config_.heading_rad, math::Vec2(u, lateral));
}

TargetSample ScriptedTarget::at(double time_s) const {
  const double walking = std::max(0.0, time_s - config_.start_delay_s);
  const double s = config_.speed_mps * walking;
  const double u = along_at_arc(s);
  const double slope = lateral_slope(u);
  const double norm = std::sqrt(1.0 + slope * slope);
  TargetSample t;
  t.time_s = time_s;
  const math::Vec2 p = point_at_along(u);
  t.position_m = math::Vec3(p.x(), p.y(), 0.0);
  t.yaw_rad = math::wrap_angle(config_.heading_rad + std::atan2(slope, 1.0));
  const bool moving = time_s >= config_.start_delay_s && config_.speed_mps > 0.0;
  const double speed = moving ? config_.speed_mps : 0.0;
  t.velocity_mps = math::Vec3(speed * std::cos(t.yaw_rad), speed * std::sin(t.yaw_rad), 0.0);
  // Signed curvature of y(u): y'' / (1 + y'^2)^(3/2); yaw rate = speed * curvature.
  t.yaw_rate_radps = speed * lateral_curvature(u) / (norm * norm * norm);
  t.path_length_m = s;
  return t;
}

std::vector<math::Vec2> ScriptedTarget::path(double length_m, double spacing_m) const {
  std::vector<math::Vec2> out;
  const double end = std::min(length_m, max_arc_m_);
  for (double s = 0.0; s <= end + 1e-9; s += spacing_m)
    out.push_back(point_at_along(along_at_arc(s)));
  return out;
}

}  // namespace uav::target
