#include "recorder/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace uav::recorder {

double horizontal_distance(const VehicleSample& v, const TargetSample& t) {
  return (v.position_m.head<2>() - t.position_m.head<2>()).norm();
}

Metrics compute_metrics(const std::map<std::int64_t, TickRecord>& ticks, const MetricsConfig& c,
                        std::int64_t steps, double sim_time_s, double wall_time_s) {
  Metrics m;
  m.follow_distance_m = c.follow_distance_m;
  m.scenario = c.scenario;
  m.seed = c.seed;
  m.steps = steps;
  m.sim_time_s = sim_time_s;
  m.wall_time_s = wall_time_s;
  m.real_time_factor = wall_time_s > 0.0 ? sim_time_s / wall_time_s : 0.0;

  double sum = 0.0, sum_sq = 0.0;
  std::int64_t n = 0, saturated = 0, debug_ticks = 0;
  bool in_contact = false;
  for (const auto& [tick, r] : ticks) {
    (void)tick;
    if (r.vehicle) {
      // Tilt: the angle between body z and world z, cos = cos(roll) cos(pitch).
      const double tilt = std::acos(std::clamp(
          std::cos(r.vehicle->euler_rad.x()) * std::cos(r.vehicle->euler_rad.y()), -1.0, 1.0));
      if (r.time_s >= c.settle_s) m.max_tilt_rad = std::max(m.max_tilt_rad, tilt);
    }
    // Clearance and collisions count over the whole run: a crash during settling still counts.
    if (r.clearance_m) {
      m.min_clearance_m = std::min(m.min_clearance_m.value_or(*r.clearance_m), *r.clearance_m);
      const bool contact = *r.clearance_m < 0.0;
      if (contact && !in_contact) ++m.collisions;
      in_contact = contact;
    }
    if (r.time_s < c.settle_s) continue;
    if (r.tilt_saturated) {
      ++debug_ticks;
      saturated += *r.tilt_saturated ? 1 : 0;
    }
    if (!r.vehicle || !r.target) continue;
    const double d = horizontal_distance(*r.vehicle, *r.target);
    sum += d;
    sum_sq += (d - c.follow_distance_m) * (d - c.follow_distance_m);
    m.distance_peak_m = std::max(m.distance_peak_m, d);
    m.altitude_max_error_m =
        std::max(m.altitude_max_error_m,
                 std::abs(r.vehicle->position_m.z() - (r.target->position_m.z() + c.height_m)));
    ++n;
  }
  m.evaluated_ticks = n;
  if (n > 0) {
    m.distance_mean_m = sum / static_cast<double>(n);
    m.distance_rms_error_m = std::sqrt(sum_sq / static_cast<double>(n));
  }
  if (debug_ticks > 0) {
    m.tilt_saturation_fraction = static_cast<double>(saturated) / static_cast<double>(debug_ticks);
  }
  if (!c.world_has_obstacles) m.min_clearance_m.reset();
  return m;
}

namespace {
std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') out += '\\';
    out += ch;
  }
  return out + "\"";
}
}  // namespace

std::string to_json(const Metrics& m) {
  const bool evaluated = m.evaluated_ticks > 0;
  std::ostringstream s;
  s << "{\n"
    << "  \"scenario\": " << quoted(m.scenario) << ",\n"
    << "  \"seed\": " << m.seed << ",\n"
    << "  \"follow_distance_m\": " << num(m.follow_distance_m)
    << ",\n"
    // No tick after settle (a run stopped early): the distance figures do not exist.
    << "  \"distance_mean_m\": " << (evaluated ? num(m.distance_mean_m) : "null") << ",\n"
    << "  \"distance_rms_error_m\": " << (evaluated ? num(m.distance_rms_error_m) : "null") << ",\n"
    << "  \"distance_peak_m\": " << (evaluated ? num(m.distance_peak_m) : "null") << ",\n"
    << "  \"min_clearance_m\": " << (m.min_clearance_m ? num(*m.min_clearance_m) : "null") << ",\n"
    << "  \"collisions\": " << m.collisions << ",\n"
    << "  \"tilt_saturation_fraction\": " << num(m.tilt_saturation_fraction) << ",\n"
    << "  \"max_tilt_rad\": " << num(m.max_tilt_rad) << ",\n"
    << "  \"altitude_max_error_m\": " << num(m.altitude_max_error_m) << ",\n"
    << "  \"evaluated_ticks\": " << m.evaluated_ticks << ",\n"
    << "  \"sim_time_s\": " << num(m.sim_time_s) << ",\n"
    << "  \"wall_time_s\": " << num(m.wall_time_s) << ",\n"
    << "  \"steps\": " << m.steps << ",\n"
    << "  \"real_time_factor\": " << num(m.real_time_factor) << ",\n"
    << "  \"samples_received\": {";
  bool first = true;
  for (const auto& [topic, n] : m.samples_received) {
    s << (first ? "\n" : ",\n") << "    " << quoted(topic) << ": " << n;
    first = false;
  }
  s << (first ? "}" : "\n  }") << ",\n  \"samples_written\": {";
  first = true;
  for (const auto& [topic, n] : m.samples_written) {
    s << (first ? "\n" : ",\n") << "    " << quoted(topic) << ": " << n;
    first = false;
  }
  // Lost = written - received, per topic the recorder subscribes to; nothing is hidden.
  std::int64_t lost_total = 0;
  s << (first ? "}" : "\n  }") << ",\n  \"samples_lost\": {";
  first = true;
  for (const auto& [topic, n] : m.samples_written) {
    const auto it = m.samples_received.find(topic);
    const std::int64_t lost =
        static_cast<std::int64_t>(n) -
        static_cast<std::int64_t>(it == m.samples_received.end() ? 0 : it->second);
    lost_total += lost;
    s << (first ? "\n" : ",\n") << "    " << quoted(topic) << ": " << lost;
    first = false;
  }
  s << (first ? "}" : "\n  }") << ",\n  \"samples_lost_total\": " << lost_total;
  s << ",\n  \"service_time_us_per_tick\": {";
  first = true;
  for (const auto& [service, t] : m.service_time) {
    s << (first ? "\n" : ",\n") << "    " << quoted(service) << ": {\"step\": "
      << num(t.step_us_per_tick) << ", \"wait\": " << num(t.wait_us_per_tick) << "}";
    first = false;
  }
  s << (first ? "}" : "\n  }") << "\n}\n";
  return s.str();
}

}  // namespace uav::recorder
