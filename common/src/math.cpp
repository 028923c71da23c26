#include "uav/math.hpp"

#include <algorithm>
#include <cmath>

namespace uav::math {

double wrap_angle(double angle_rad) {
  double a = std::fmod(angle_rad + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

Mat3 rotation_from_euler(const Vec3& euler_rad) {
  return (Eigen::AngleAxisd(euler_rad.z(), Vec3::UnitZ()) *
          Eigen::AngleAxisd(euler_rad.y(), Vec3::UnitY()) *
          Eigen::AngleAxisd(euler_rad.x(), Vec3::UnitX()))
      .toRotationMatrix();
}

Vec3 euler_from_rotation(const Mat3& r) {
  // R = Rz Ry Rx: r20 = -sin(theta), r21 = cos(theta) sin(phi), r22 = cos(theta) cos(phi),
  // r10 = sin(psi) cos(theta), r00 = cos(psi) cos(theta).
  const double sin_pitch = std::clamp(-r(2, 0), -1.0, 1.0);
  const double pitch = std::asin(sin_pitch);
  double roll, yaw;
  if (std::abs(sin_pitch) < 1.0 - 1e-12) {
    roll = std::atan2(r(2, 1), r(2, 2));
    yaw = std::atan2(r(1, 0), r(0, 0));
  } else {  // gimbal lock: only roll - yaw (or roll + yaw) is defined; put it all in yaw
    roll = 0.0;
    yaw = std::atan2(-r(0, 1), r(1, 1));
  }
  return {roll, pitch, yaw};
}

Mat3 euler_rates_matrix(const Vec3& e) {
  const double sr = std::sin(e.x()), cr = std::cos(e.x());
  const double tp = std::tan(e.y()), cp = std::cos(e.y());
  Mat3 w;
  w << 1.0, sr * tp, cr * tp,  //
      0.0, cr, -sr,            //
      0.0, sr / cp, cr / cp;
  return w;
}

Mat3 euler_rates_matrix_inverse(const Vec3& e) {
  const double sr = std::sin(e.x()), cr = std::cos(e.x());
  const double sp = std::sin(e.y()), cp = std::cos(e.y());
  Mat3 w_inv;
  w_inv << 1.0, 0.0, -sp,  //
      0.0, cr, sr * cp,    //
      0.0, -sr, cr * cp;
  return w_inv;
}

Vec2 world_to_heading(double yaw_rad, const Vec2& v) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  return {c * v.x() + s * v.y(), -s * v.x() + c * v.y()};
}

Vec2 heading_to_world(double yaw_rad, const Vec2& v) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

}  // namespace uav::math
