// The constant-velocity Kalman filter of tracker.hpp. State (px, py, vx, vy); the measurement is
// the detection's ground point (x, y), so H = [I 0] and every step is the linear Kalman filter
// (the nonlinearity lives in the detection-to-world map, linearised once per detection for R).
#include "tracker/tracker.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace uav::tracker {
namespace {

using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;
using Mat2 = Eigen::Matrix2d;

constexpr double kPoseHistoryS = 2.0;        // [s] poses kept behind the newest
constexpr double kTimeToleranceS = 1e-9;     // [s] a pose this much after a measurement is "at" it
constexpr double kCovarianceFloorM2 = 1e-6;  // [m^2] added to every detection's covariance

void require_positive(const char* name, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    std::ostringstream message;
    message << "tracker: " << name << " must be positive and finite (got " << value << ")";
    throw std::invalid_argument(message.str());
  }
}

// A detection as a ground point with its covariance.
struct Measurement {
  math::Vec2 z = math::Vec2::Zero();
  Mat2 R = Mat2::Identity();
};

bool valid(const DetectionIn& d) {
  return std::isfinite(d.azimuth_rad) && std::isfinite(d.elevation_rad) &&
         std::isfinite(d.range_m) && d.range_m > 0.0 && std::isfinite(d.sigma_bearing_rad) &&
         d.sigma_bearing_rad >= 0.0 && std::isfinite(d.sigma_range_m) && d.sigma_range_m >= 0.0;
}

// p = position + R * r * (cos el cos az, cos el sin az, sin el); z = (p.x, p.y). The covariance
// through the analytic Jacobian of p with respect to (az, el, r), its first two rows.
Measurement to_world(const VehicleSample& pose, const DetectionIn& d) {
  const math::Mat3 rotation = math::rotation_from_euler(pose.euler_rad);
  const double ca = std::cos(d.azimuth_rad), sa = std::sin(d.azimuth_rad);
  const double ce = std::cos(d.elevation_rad), se = std::sin(d.elevation_rad);
  const math::Vec3 direction(ce * ca, ce * sa, se);
  const math::Vec3 d_azimuth(-ce * sa, ce * ca, 0.0);    // d direction / d az
  const math::Vec3 d_elevation(-se * ca, -se * sa, ce);  // d direction / d el
  Eigen::Matrix3d jacobian;                              // columns: d p / d (az, el, r)
  jacobian.col(0) = rotation * (d.range_m * d_azimuth);
  jacobian.col(1) = rotation * (d.range_m * d_elevation);
  jacobian.col(2) = rotation * direction;
  const Eigen::Matrix<double, 2, 3> j = jacobian.topRows<2>();
  const Eigen::Vector3d variances(d.sigma_bearing_rad * d.sigma_bearing_rad,
                                  d.sigma_bearing_rad * d.sigma_bearing_rad,
                                  d.sigma_range_m * d.sigma_range_m);
  Measurement m;
  const math::Vec3 p = pose.position_m + rotation * (d.range_m * direction);
  m.z = p.head<2>();
  m.R = j * variances.asDiagonal() * j.transpose();
  m.R = 0.5 * (m.R + m.R.transpose()).eval();
  m.R += kCovarianceFloorM2 * Mat2::Identity();
  return m;
}

// The CV model over dt (either sign): F and the discrete Q of white acceleration of PSD q per
// axis, q [[|dt|^3/3, dt|dt|/2], [dt|dt|/2, |dt|]] (for dt < 0 the covariance of retrodiction).
void predict(double dt, double q, Vec4& x, Mat4& P) {
  if (dt == 0.0) return;
  Mat4 F = Mat4::Identity();
  F(0, 2) = dt;
  F(1, 3) = dt;
  const double a = std::abs(dt);
  const double qpp = q * a * a * a / 3.0, qpv = q * dt * a / 2.0, qvv = q * a;
  Mat4 Q = Mat4::Zero();
  Q(0, 0) = Q(1, 1) = qpp;
  Q(2, 2) = Q(3, 3) = qvv;
  Q(0, 2) = Q(2, 0) = Q(1, 3) = Q(3, 1) = qpv;
  x = F * x;
  P = F * P * F.transpose() + Q;
  P = 0.5 * (P + P.transpose()).eval();
}

}  // namespace

Tracker::Tracker(const TrackerConfig& config) : config_(config) {
  require_positive("acceleration_psd", config.acceleration_psd);
  require_positive("gate", config.gate);
  require_positive("lost_timeout_s", config.lost_timeout_s);
  require_positive("reacquire_radius_m", config.reacquire_radius_m);
  require_positive("initial_velocity_sigma_mps", config.initial_velocity_sigma_mps);
}

void Tracker::add_pose(const VehicleSample& vehicle) {
  if (!std::isfinite(vehicle.time_s)) return;
  // Kept in time order; a pose at the time of a kept one replaces it.
  auto at =
      std::lower_bound(poses_.begin(), poses_.end(), vehicle.time_s,
                       [](const VehicleSample& kept, double time) { return kept.time_s < time; });
  if (at != poses_.end() && at->time_s == vehicle.time_s) {
    *at = vehicle;
  } else {
    poses_.insert(at, vehicle);
  }
  // Drop what no measurement of the last kPoseHistoryS can need: keep the newest pose at or
  // before newest - kPoseHistoryS.
  const double oldest_needed = poses_.back().time_s - kPoseHistoryS;
  while (poses_.size() > 1 && poses_[1].time_s <= oldest_needed) poses_.pop_front();
}

void Tracker::update(double measurement_time_s, const std::vector<DetectionIn>& detections) {
  const auto count = static_cast<std::uint64_t>(detections.size());
  if (detections.empty()) return;
  if (!std::isfinite(measurement_time_s)) {
    track_.rejected += count;
    return;
  }
  // The newest pose at or before the measurement time.
  const VehicleSample* pose = nullptr;
  for (auto it = poses_.rbegin(); it != poses_.rend(); ++it) {
    if (it->time_s <= measurement_time_s + kTimeToleranceS) {
      pose = &*it;
      break;
    }
  }
  // No pose to place it with, or older than the state (frames come in order; never rewind).
  if (pose == nullptr || (track_.initialised && measurement_time_s < track_.time_s)) {
    track_.rejected += count;
    return;
  }

  std::vector<Measurement> measurements;
  measurements.reserve(detections.size());
  std::uint64_t invalid = 0;
  for (const DetectionIn& d : detections) {
    if (valid(d)) {
      measurements.push_back(to_world(*pose, d));
    } else {
      ++invalid;
    }
  }
  track_.rejected += invalid;
  if (measurements.empty()) return;
  // One of the frame's detections was used: the others are rejected.
  const auto used = [&]() {
    track_.accepted += 1;
    track_.rejected += measurements.size() - 1;
    track_.last_detection_s = measurement_time_s;
    track_.time_s = measurement_time_s;
  };
  const auto restart = [&](const Measurement& m) {
    x_ << m.z, 0.0, 0.0;
    P_.setZero();
    P_.topLeftCorner<2, 2>() = m.R;
    const double v2 = config_.initial_velocity_sigma_mps * config_.initial_velocity_sigma_mps;
    P_(2, 2) = P_(3, 3) = v2;
    track_.initialised = true;
    used();
  };

  // A track starts (and a lost one restarts away from its prediction) on two detections of
  // successive frames that agree: one of this frame within reacquire_radius_m of one of the
  // previous frame's. A lone false detection, anywhere in the field of view, starts nothing.
  const auto confirm = [&]() {
    const bool recent = measurement_time_s - candidates_time_s_ <= kConfirmWindow_s;
    std::size_t best = measurements.size();
    double best_distance = std::numeric_limits<double>::infinity();
    if (recent) {
      for (std::size_t i = 0; i < measurements.size(); ++i) {
        for (const math::Vec2& c : candidates_) {
          const double distance = (measurements[i].z - c).norm();
          if (distance < best_distance) {
            best_distance = distance;
            best = i;
          }
        }
      }
    }
    if (best_distance <= config_.reacquire_radius_m) {
      candidates_.clear();
      restart(measurements[best]);
      return;
    }
    candidates_.clear();
    for (const Measurement& m : measurements) candidates_.push_back(m.z);
    candidates_time_s_ = measurement_time_s;
    track_.rejected += measurements.size();
  };
  if (!track_.initialised) {
    confirm();
    return;
  }

  Vec4 x = x_;
  Mat4 P = P_;
  predict(measurement_time_s - track_.time_s, config_.acceleration_psd, x, P);
  const bool lost = measurement_time_s - track_.last_detection_s > config_.lost_timeout_s;

  if (lost) {
    // The nearest detection within the radius of the prediction restarts the track.
    std::size_t best = measurements.size();
    double best_distance = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < measurements.size(); ++i) {
      const double distance = (measurements[i].z - x.head<2>()).norm();
      if (distance < best_distance) {
        best_distance = distance;
        best = i;
      }
    }
    if (best_distance <= config_.reacquire_radius_m) {
      restart(measurements[best]);
    } else {
      confirm();  // the person may have gone where the prediction did not
    }
    return;
  }

  // Gate on the normalised innovation squared; the smallest within the gate updates.
  std::size_t best = measurements.size();
  double best_nis = std::numeric_limits<double>::infinity();
  math::Vec2 best_innovation = math::Vec2::Zero();
  Mat2 best_s = Mat2::Identity();
  for (std::size_t i = 0; i < measurements.size(); ++i) {
    const math::Vec2 innovation = measurements[i].z - x.head<2>();
    const Mat2 s = P.topLeftCorner<2, 2>() + measurements[i].R;
    const double nis = innovation.dot(s.ldlt().solve(innovation));
    if (std::isfinite(nis) && nis <= config_.gate && nis < best_nis) {
      best_nis = nis;
      best = i;
      best_innovation = innovation;
      best_s = s;
    }
  }
  if (best == measurements.size()) {
    track_.rejected += measurements.size();
    return;
  }
  // K = P H^T S^-1; Joseph form keeps P symmetric positive definite.
  const Eigen::Matrix<double, 4, 2> PHt = P.leftCols<2>();
  const Eigen::Matrix<double, 4, 2> K = best_s.ldlt().solve(PHt.transpose()).transpose();
  x += K * best_innovation;
  Mat4 IKH = Mat4::Identity();
  IKH.leftCols<2>() -= K;
  P = IKH * P * IKH.transpose() + K * measurements[best].R * K.transpose();
  x_ = x;
  P_ = 0.5 * (P + P.transpose());
  used();
}

Track Tracker::estimate(double time_s) const {
  Track out = track_;
  out.time_s = time_s;
  if (!track_.initialised) {
    out.lost = true;
    return out;
  }
  Vec4 x = x_;
  Mat4 P = P_;
  predict(time_s - track_.time_s, config_.acceleration_psd, x, P);
  out.position_m = x.head<2>();
  out.velocity_mps = x.tail<2>();
  out.covariance = P;
  out.lost = time_s - track_.last_detection_s > config_.lost_timeout_s;
  return out;
}

}  // namespace uav::tracker
