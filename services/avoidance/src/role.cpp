// The avoidance role, declared once (uav/roles.hpp): what the registry, the topic table, the
// scenario and the tools know of it.
#include "uav/roles.hpp"
#include "uav/scenario.hpp"

namespace uav::avoidance {
namespace {

Schema schema(AvoidanceConfig& c) {
  Schema s("avoidance");
  s.number("rate_hz", &c.rate_hz, 0.0, 1000.0, "Hz",
           "its tick rate: 0 is run.rate_hz; else run.rate_hz must be a multiple of it");
  s.flag("enabled", &c.enabled, "false: the field outputs zero")
      .choice("combine", &c.combine,
              {{"closest", AvoidanceConfig::Combine::kClosest},
               {"sum", AvoidanceConfig::Combine::kSum}},
              "raw force from the closest hit (report section 4.6) or summed over all hits")
      .number("repulsive_gain", &c.repulsive_gain, 0.0, 100.0, "", "k_rep (section 4.3)")
      .number("vortex_gain", &c.vortex_gain, 0.0, 100.0, "", "k_vor (section 4.4)")
      .number("influence", &c.influence_m, 0.05, 50.0, "m", "d0: field influence radius")
      .number("drone_radius", &c.drone_radius_m, 0.0, 5.0, "m", "clearance adjustment")
      .flag("shaping", &c.shaping,
            "true: sigma(d)^3 with drone radius and d_min (4.3); false: the unbounded law of 4.1")
      .number("min_distance", &c.min_distance_m, 0.0, 5.0, "m", "d_min: shaping lower bound")
      .flag("smoothing", &c.smoothing, "exponential smoothing on (section 4.6)")
      .number("smoothing_factor", &c.smoothing_factor, 0.0, 1.0, "", "alpha of the smoothing")
      .flag("saturation", &c.saturation, "force saturation on")
      .number("max_force", &c.max_force, 0.0, 100.0, "", "clamp on each force component")
      .flag("damping", &c.damping, "velocity-projection damping on")
      .number("damping_gain", &c.damping_gain, 0.0, 100.0, "", "damping along the obstacle")
      .flag("blending", &c.blending, "continuous blending weight w on (section 4.5)")
      .number("d_on", &c.d_on, 0.0, 50.0, "m", "activation distance")
      .number("d_off", &c.d_off, 0.0, 50.0, "m", "deactivation distance (> d_on)")
      .number("d_soft", &c.d_soft, 0.0, 50.0, "m", "soft entry band")
      .flag("hysteresis", &c.hysteresis, "avoid-mode hysteresis on (section 4.6)")
      .flag("moving_obstacles", &c.moving_obstacles,
            "a moving obstacle's velocity turns the vortex behind it (report 6.2)")
      .number("moving_lookahead_s", &c.moving_lookahead_s, 0.0, 10.0, "s",
              "an approaching obstacle is felt as if this long nearer")
      .number("moving_min_speed_mps", &c.moving_min_speed_mps, 0.0, 10.0, "m/s",
              "slower obstacles count as static")
      .flag("adaptive_influence", &c.adaptive_influence,
            "doorways: d0 shrinks between opposite walls, no vortex there (report 6.2)")
      .number("adaptive_margin_m", &c.adaptive_margin_m, 0.0, 5.0, "m",
              "the shrunk d0 is the centred clearance plus this");
  return s;
}

// The field's own consistency, beyond each key's range.
void check(const Scenario& s) {
  const AvoidanceConfig& c = s.avoidance;
  if (c.d_off <= c.d_on) {
    throw ParamError(s.file + ": avoidance.d_off = " + format_number(c.d_off) +
                     " must be greater than avoidance.d_on = " + format_number(c.d_on));
  }
  if (c.min_distance_m >= c.influence_m) {
    throw ParamError(s.file + ": avoidance.min_distance = " + format_number(c.min_distance_m) +
                     " must be less than avoidance.influence = " + format_number(c.influence_m));
  }
}

}  // namespace

roles::Role role() {
  roles::Role r;
  r.name = "avoidance";
  r.executables = {"uav_avoidance"};
  r.answers_ticks = true;
  r.control_path = true;
  r.start_order = 70;
  r.meaning = "the vortex potential field and its heuristics";
  r.topics = {
      roles::ack_row("sim/ack/avoidance", "the avoidance's lockstep answers"),
      {"avoidance/command", "uav::msg::AvoidanceCommand", "control", "watched", "record", false,
       "the vortex field's force and its parts"},
  };
  r.sections = {roles::typed_section("avoidance", &Scenario::avoidance, schema, check)};
  return r;
}

}  // namespace uav::avoidance
