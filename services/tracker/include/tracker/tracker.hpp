// The target tracker: a constant-velocity Kalman filter (PX4's follow-me target estimator is an
// alpha-beta-gamma filter of the same kind) turning the detector's body-frame detections into the
// person's world position and velocity on the ground plane, with its covariance and a lost flag.
// Eigen only; no clock: the same calls give the same track bit for bit.
//
// State x = (px, py, vx, vy), world frame; model: white acceleration of power spectral density
// acceleration_psd (discrete Q of the continuous CV model). A detection (azimuth, elevation,
// range in the vehicle's body frame at its measurement time) becomes a world point with the
// vehicle's pose of that time, which the tracker keeps (add_pose, newest-at-or-before): the
// point p = position + R(euler) * range * (cos el cos az, cos el sin az, sin el), its ground
// projection (x, y), and its 2 x 2 covariance from the bearing and range sigmas through the
// Jacobian of that map (the vertical is dropped: the person walks on the ground).
//
// Each frame's detections are gated on their normalised innovation squared against `gate` and
// the one with the smallest is used (the others, false alarms or clutter, are rejected and
// counted). The filter's state lives at the measurement time of its newest update; estimate(t)
// predicts it to t without changing it. Frames come in measurement-time order (one latency), so
// no rewinding is needed.
//
// Lost: no accepted detection for lost_timeout_s. The track keeps predicting (its covariance
// grows); while lost, a detection within reacquire_radius_m of the prediction restarts the track
// there (position from the detection, velocity zero with initial_velocity_sigma_mps).
// Starting: a track starts on two detections of successive frames (at most 0.5 s apart) within
// reacquire_radius_m of each other, at the second; so does a lost track whose person turns up
// away from its prediction. A lone false detection starts nothing. Before that there is no track
// (estimate() says lost, with no position).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::tracker {

struct DetectionIn {
  double azimuth_rad = 0.0;
  double elevation_rad = 0.0;
  double range_m = 0.0;
  double sigma_bearing_rad = 0.0;
  double sigma_range_m = 0.0;
};

struct Track {
  bool initialised = false;  // false before the first detection
  bool lost = true;
  double time_s = 0.0;                          // the time it is predicted to
  double last_detection_s = 0.0;                // measurement time of the newest accepted one
  math::Vec2 position_m = math::Vec2::Zero();   // world frame
  math::Vec2 velocity_mps = math::Vec2::Zero();
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Zero();
  std::uint64_t accepted = 0, rejected = 0;
};

class Tracker {
 public:
  // Throws std::invalid_argument for a non-positive psd, gate, timeout or sigma.
  explicit Tracker(const TrackerConfig& config);

  // The vehicle's pose at a tick (truth or estimate), kept for about 2 s to place detections.
  void add_pose(const VehicleSample& vehicle);
  // One frame: its measurement time and detections (none: nothing seen). Frames with no kept
  // pose at or before their time are dropped (counted rejected).
  void update(double measurement_time_s, const std::vector<DetectionIn>& detections);
  // The track predicted to time_s (lost set when the newest detection is older than
  // lost_timeout_s at time_s).
  Track estimate(double time_s) const;

 private:
  TrackerConfig config_;
  std::deque<VehicleSample> poses_;
  Track track_;  // at the measurement time of its newest update
  Eigen::Vector4d x_ = Eigen::Vector4d::Zero();
  Eigen::Matrix4d P_ = Eigen::Matrix4d::Zero();
  // Detections of the last frame that started nothing: a track starts when the next frame has
  // one near one of them (within kConfirmWindow_s).
  std::vector<math::Vec2> candidates_;
  double candidates_time_s_ = -1e300;
  static constexpr double kConfirmWindow_s = 0.5;
};

}  // namespace uav::tracker
