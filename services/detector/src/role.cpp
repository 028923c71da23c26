// The detector role, declared once (uav/roles.hpp): what the registry, the topic table, the
// scenario and the tools know of it.
#include "uav/roles.hpp"
#include "uav/scenario.hpp"

namespace uav::detector {
namespace {

Schema schema(DetectorConfig& c) {
  Schema s("detector");
  s.number("rate_hz", &c.rate_hz, 0.1, 1000.0, "Hz",
           "frames per second; run.rate_hz must be a multiple")
      .number("fov_horizontal_rad", &c.fov_horizontal_rad, 0.01, 3.1, "rad",
              "field of view, full horizontal angle")
      .number("fov_vertical_rad", &c.fov_vertical_rad, 0.01, 3.1, "rad",
              "field of view, full vertical angle")
      .number("camera_pitch_rad", &c.camera_pitch_rad, -1.5, 1.5, "rad",
              "optical axis below the body x axis")
      .number("range_m", &c.range_m, 0.1, 1000.0, "m", "nothing farther is seen")
      .number("latency_s", &c.latency_s, 0.0, 2.0, "s",
              "a frame shows the world this long before it arrives")
      .number("bearing_sigma_rad", &c.bearing_sigma_rad, 0.0, 1.0, "rad", "bearing noise")
      .number("range_sigma_per_m", &c.range_sigma_per_m, 0.0, 1.0, "",
              "range noise sigma per metre of range")
      .number("detection_probability", &c.detection_probability, 0.0, 1.0, "",
              "probability of seeing a visible person at zero range")
      .number("detection_probability_far", &c.detection_probability_far, 0.0, 1.0, "",
              "the same at range_m (linear between)")
      .number("false_detections", &c.false_detections, 0.0, 10.0, "",
              "expected false detections per frame")
      .number("target_height_m", &c.target_height_m, 0.0, 3.0, "m",
              "the point of the person the camera sees")
      .integer("seed", &c.seed, 0, 4294967295.0, "seed of the detector's draws");
  return s;
}

}  // namespace

roles::Role role() {
  roles::Role r;
  r.name = "detector";
  r.executables = {"uav_detector"};
  r.answers_ticks = true;
  r.control_path = true;
  r.start_order = 50;
  r.meaning = "camera-like detector of the person: field of view, range, noise, occlusion";
  r.topics = {
      roles::ack_row(
          "sim/ack/detector",
          "the detector's readiness answer (its ticks are answered by sensors/detections)"),
      {"sensors/detections", "uav::msg::TargetDetections", "control", "control", "record", false,
       "the detector's frames: bearings and ranges of what it saw, never the truth"},
  };
  r.sections = {roles::typed_section("detector", &Scenario::detector, schema)};
  return r;
}

}  // namespace uav::detector
