// The camera-like person detector (see detector/camera.hpp for the model).
//
// Conventions of this file:
//  - Body frame FLU; R_wb = rotation_from_euler(eta). The camera frame is the body frame rotated
//    by +camera_pitch_rad about body y (R_bc = Ry(pitch)): its x axis, the optical axis, is
//    (cos p, 0, -sin p) in the body, pitched down for a positive pitch.
//  - Angles of a direction d in a frame: azimuth atan2(d_y, d_x) (left positive), elevation
//    atan2(d_z, hypot(d_x, d_y)) (up positive).
//  - Frame truth: `visible` when in range, in the field of view and with a clear line of sight;
//    `occluded` when in range and in the field of view but the line of sight is blocked (by the
//    map or a walker). So at most one of them is set; neither: out of range or out of view.
//  - Draws per frame (always, whatever is seen): u (detection), three standard normals
//    (azimuth, elevation, range noise; two uniforms each, Box-Muller), the Poisson count
//    (Knuth: count + 1 uniforms), then per false detection four uniforms: its camera azimuth,
//    its camera elevation, its range, and its place in the frame's list (so the list's order
//    does not tell a false detection from the person).
#include "detector/camera.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include "uav/world.hpp"

namespace uav::detector {

namespace {

using math::Mat3;
using math::Vec3;

// R_bc: camera to body, a rotation by `pitch` about body y.
Mat3 camera_to_body(double pitch) {
  const double c = std::cos(pitch), s = std::sin(pitch);
  Mat3 r;
  r << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c;
  return r;
}

double azimuth_of(const Vec3& d) { return std::atan2(d.y(), d.x()); }
double elevation_of(const Vec3& d) { return std::atan2(d.z(), std::hypot(d.x(), d.y())); }

Vec3 direction_of(double azimuth, double elevation) {
  return {std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
          std::sin(elevation)};
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("detector: " + what);
}

double unit_uniform(std::mt19937& g) {
  // 32 random bits mapped to the open interval (0, 1); mt19937's sequence is fixed by the
  // standard, this mapping by us.
  return (static_cast<double>(g() & 0xffffffffu) + 0.5) / 4294967296.0;
}

double standard_normal(std::mt19937& g) {
  // Box-Muller; u1 > 0, so the logarithm is finite.
  const double u1 = unit_uniform(g);
  const double u2 = unit_uniform(g);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * math::kPi * u2);
}

unsigned poisson(std::mt19937& g, double mean) {
  // Knuth: multiply uniforms until the product falls to exp(-mean) or below.
  const double limit = std::exp(-mean);
  unsigned k = 0;
  double product = unit_uniform(g);
  while (product > limit) {
    ++k;
    product *= unit_uniform(g);
  }
  return k;
}

}  // namespace

Camera::Camera(const DetectorConfig& config, const octomap::OcTree* map, double run_rate_hz,
               double step_s)
    : config_(config), map_(map), generator_(config.seed) {
  require(std::isfinite(run_rate_hz) && run_rate_hz > 0.0, "run.rate_hz must be positive");
  require(std::isfinite(step_s) && step_s > 0.0, "the step must be positive");
  require(std::isfinite(config.rate_hz) && config.rate_hz > 0.0 && config.rate_hz <= run_rate_hz,
          "rate_hz must be positive and at most run.rate_hz");
  const double ratio = run_rate_hz / config.rate_hz;
  const double period = std::round(ratio);
  require(std::abs(ratio - period) <= 1e-9 * ratio, "rate_hz " + std::to_string(config.rate_hz) +
                                                        " does not divide run.rate_hz " +
                                                        std::to_string(run_rate_hz));
  period_ticks_ = static_cast<std::int64_t>(period);
  require(config.fov_horizontal_rad > 0.0 && config.fov_horizontal_rad < math::kPi,
          "fov_horizontal_rad must lie in (0, pi)");
  require(config.fov_vertical_rad > 0.0 && config.fov_vertical_rad < math::kPi,
          "fov_vertical_rad must lie in (0, pi)");
  require(std::isfinite(config.camera_pitch_rad), "camera_pitch_rad must be finite");
  require(std::isfinite(config.range_m) && config.range_m > 0.0, "range_m must be positive");
  require(config.detection_probability >= 0.0 && config.detection_probability <= 1.0,
          "detection_probability must lie in [0, 1]");
  require(config.detection_probability_far >= 0.0 && config.detection_probability_far <= 1.0,
          "detection_probability_far must lie in [0, 1]");
  require(std::isfinite(config.bearing_sigma_rad) && config.bearing_sigma_rad >= 0.0,
          "bearing_sigma_rad must not be negative");
  require(std::isfinite(config.range_sigma_per_m) && config.range_sigma_per_m >= 0.0,
          "range_sigma_per_m must not be negative");
  require(std::isfinite(config.false_detections) && config.false_detections >= 0.0,
          "false_detections must not be negative");
  require(std::isfinite(config.latency_s) && config.latency_s >= 0.0,
          "latency_s must not be negative");
  require(std::isfinite(config.target_height_m), "target_height_m must be finite");
  latency_steps_ = static_cast<std::size_t>(std::llround(config.latency_s / step_s));
}

std::optional<Frame> Camera::step(const VehicleSample& vehicle, const TargetSample& target,
                                  const std::vector<WalkerSample>& walkers) {
  history_.push_back(Seen{vehicle, target, walkers});
  while (history_.size() > latency_steps_ + 1) history_.pop_front();
  if (vehicle.tick % period_ticks_ != 0) return std::nullopt;

  const VehicleSample& seen_vehicle = history_.front().vehicle;
  const TargetSample& seen_target = history_.front().target;
  const std::vector<WalkerSample>& seen_walkers = history_.front().walkers;
  Frame frame;
  frame.tick = vehicle.tick;
  frame.time_s = vehicle.time_s;
  frame.measurement_time_s = seen_vehicle.time_s;

  // The person in the camera and body frames.
  const Vec3 camera = seen_vehicle.position_m;
  const Vec3 person = seen_target.position_m + Vec3(0.0, 0.0, config_.target_height_m);
  const Vec3 line = person - camera;
  const double range = line.norm();
  const Mat3 world_to_body = math::rotation_from_euler(seen_vehicle.euler_rad).transpose();
  const Mat3 body_from_camera = camera_to_body(config_.camera_pitch_rad);
  const Vec3 in_body = world_to_body * line;
  const Vec3 in_camera = body_from_camera.transpose() * in_body;
  const bool in_range = range > 0.0 && range <= config_.range_m;
  const bool in_view = std::abs(azimuth_of(in_camera)) <= 0.5 * config_.fov_horizontal_rad &&
                       std::abs(elevation_of(in_camera)) <= 0.5 * config_.fov_vertical_rad;
  if (in_range && in_view) {
    const Vec3 direction = line / range;
    bool blocked = false;
    if (map_ != nullptr) {
      const auto wall = world::first_occupied(*map_, camera, direction, 0.0, range);
      blocked = wall.has_value() && *wall < range;
    }
    if (!blocked && !seen_walkers.empty()) {
      const auto walker = cast_walkers(seen_walkers, camera, direction, 0.0, range);
      blocked = walker.has_value() && walker->range_m < range;
    }
    frame.visible = !blocked;
    frame.occluded = blocked;
  }

  // The draws, in their fixed order.
  const double u_detect = unit_uniform(generator_);
  const double n_azimuth = standard_normal(generator_);
  const double n_elevation = standard_normal(generator_);
  const double n_range = standard_normal(generator_);
  const double p = config_.detection_probability +
                   (range / config_.range_m) *
                       (config_.detection_probability_far - config_.detection_probability);
  if (frame.visible && u_detect < p) {
    Detection d;
    d.sigma_bearing_rad = config_.bearing_sigma_rad;
    d.sigma_range_m = config_.range_sigma_per_m * range;
    d.azimuth_rad = math::wrap_angle(azimuth_of(in_body) + d.sigma_bearing_rad * n_azimuth);
    d.elevation_rad = elevation_of(in_body) + d.sigma_bearing_rad * n_elevation;
    d.range_m = std::max(0.0, range + d.sigma_range_m * n_range);
    frame.detections.push_back(d);
  }
  const unsigned false_count = poisson(generator_, config_.false_detections);
  for (unsigned i = 0; i < false_count; ++i) {
    const double azimuth = (unit_uniform(generator_) - 0.5) * config_.fov_horizontal_rad;
    const double elevation = (unit_uniform(generator_) - 0.5) * config_.fov_vertical_rad;
    const double r = unit_uniform(generator_) * config_.range_m;
    const double u_place = unit_uniform(generator_);
    const Vec3 body = body_from_camera * direction_of(azimuth, elevation);
    Detection d;
    d.azimuth_rad = azimuth_of(body);
    d.elevation_rad = elevation_of(body);
    d.range_m = r;
    d.sigma_bearing_rad = config_.bearing_sigma_rad;
    d.sigma_range_m = config_.range_sigma_per_m * r;
    d.false_alarm = true;
    const auto size = static_cast<double>(frame.detections.size());
    const auto place =
        std::min(static_cast<std::size_t>(u_place * (size + 1.0)), frame.detections.size());
    frame.detections.insert(frame.detections.begin() + static_cast<std::ptrdiff_t>(place), d);
  }
  return frame;
}

}  // namespace uav::detector
