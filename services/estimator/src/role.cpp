// The estimator role, declared once (uav/roles.hpp): what the registry, the topic table, the
// scenario and the tools know of it.
#include "uav/roles.hpp"
#include "uav/scenario.hpp"

namespace uav::estimator {
namespace {

Schema schema(EstimatorConfig& c) {
  Schema s("estimator");
  s.number("rate_hz", &c.rate_hz, 0.0, 1000.0, "Hz",
           "its tick rate: 0 is run.rate_hz; must equal the sensors' rate (one IMU sample a step)")
      .number("initial_position_sigma_m", &c.initial_position_sigma_m, 1e-4, 100.0, "m",
              "initial position uncertainty, 1 sigma")
      .number("initial_velocity_sigma_mps", &c.initial_velocity_sigma_mps, 1e-4, 100.0, "m/s",
              "initial velocity uncertainty, 1 sigma")
      .number("initial_attitude_sigma_rad", &c.initial_attitude_sigma_rad, 1e-5, 3.0, "rad",
              "initial attitude uncertainty, 1 sigma")
      .vector("initial_position_error_m", &c.initial_position_error_m, -100.0, 100.0, "m",
              "the initial guess is the declared start plus this (convergence tests)")
      .number("position_gate", &c.position_gate, 0.1, 1e6, "",
              "chi-square gate on a fix's normalised innovation (3 dof)")
      .number("altimeter_gate", &c.altimeter_gate, 0.1, 1e6, "",
              "chi-square gate on an altimeter sample's normalised innovation (1 dof)")
      .number("history_s", &c.history_s, 0.0, 5.0, "s",
              "how far back a delayed measurement can be fused (rewound and replayed)");
  return s;
}

}  // namespace

roles::Role role() {
  roles::Role r;
  r.name = "estimator";
  r.executables = {"uav_estimator", "uav_estimator_truth"};
  r.answers_ticks = true;
  r.control_path = true;
  r.start_order = 40;
  r.meaning =
      "error-state EKF over IMU, position fix and altimeter (uav_estimator_truth: the truth)";
  r.topics = {
      roles::ack_row(
          "sim/ack/estimator",
          "the estimator's readiness answer (its ticks are answered by vehicle/estimate)"),
      {"vehicle/estimate", "uav::msg::VehicleEstimate", "control", "control", "record", false,
       "the estimator's pose, velocity and covariance: what the controller flies on"},
  };
  r.sections = {roles::typed_section("estimator", &Scenario::estimator, schema)};
  return r;
}

}  // namespace uav::estimator
