// The tracker role, declared once (uav/roles.hpp): what the registry, the topic table, the
// scenario and the tools know of it.
#include "uav/roles.hpp"
#include "uav/scenario.hpp"

namespace uav::tracker {
namespace {

Schema schema(TrackerConfig& c) {
  Schema s("tracker");
  s.number("rate_hz", &c.rate_hz, 0.0, 1000.0, "Hz",
           "its tick rate: 0 is run.rate_hz; else run.rate_hz must be a multiple of it")
      .number("acceleration_psd", &c.acceleration_psd, 1e-6, 1e3, "m^2/s^3",
              "white acceleration of the person (constant-velocity model)")
      .number("gate", &c.gate, 0.1, 1e6, "", "chi-square gate on a detection (2 dof)")
      .number("lost_timeout_s", &c.lost_timeout_s, 0.01, 60.0, "s",
              "no accepted detection for this long: the track is lost")
      .number("reacquire_radius_m", &c.reacquire_radius_m, 0.01, 100.0, "m",
              "lost: a detection this near the prediction restarts the track")
      .number("initial_velocity_sigma_mps", &c.initial_velocity_sigma_mps, 1e-3, 100.0, "m/s",
              "velocity uncertainty of a new track");
  return s;
}

}  // namespace

roles::Role role() {
  roles::Role r;
  r.name = "tracker";
  r.executables = {"uav_tracker"};
  r.answers_ticks = true;
  r.control_path = true;
  r.start_order = 60;
  r.meaning = "constant-velocity Kalman filter from detections to the person's track";
  r.topics = {
      roles::ack_row("sim/ack/tracker",
                     "the tracker's readiness answer (its ticks are answered by target/estimate)"),
      {"target/estimate", "uav::msg::TargetTrack", "control", "watched", "record", false,
       "the tracker's person: what the controller follows when the run has a tracker"},
  };
  r.sections = {roles::typed_section("tracker", &Scenario::tracker, schema)};
  return r;
}

}  // namespace uav::tracker
