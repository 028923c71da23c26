// Frames and attitude: ZYX Euler angles, rotations, W(eta) and body/world transforms.
// World frame: z up. Body frame: x forward, y left, z up (FLU). eta = (phi, theta, psi) is the
// ZYX (yaw-pitch-roll) sequence: R_wb = Rz(psi) * Ry(theta) * Rx(phi) maps body to world.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace uav::math {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

constexpr double kGravity = 9.81;  // [m/s^2], as in the report's thrust law (section 3.1)
constexpr double kPi = 3.14159265358979323846;

// Wraps an angle to (-pi, pi].
double wrap_angle(double angle_rad);

// R_wb from ZYX Euler angles eta = (roll phi, pitch theta, yaw psi).
Mat3 rotation_from_euler(const Vec3& euler_rad);

// ZYX Euler angles of R_wb; pitch in [-pi/2, pi/2], roll and yaw in (-pi, pi].
Vec3 euler_from_rotation(const Mat3& rotation);

// W(eta): euler_rates = W(eta) * body_rates (report section 2.3). Singular at theta = +-pi/2.
Mat3 euler_rates_matrix(const Vec3& euler_rad);

// W(eta)^-1: body_rates = W^-1 * euler_rates. Defined everywhere.
Mat3 euler_rates_matrix_inverse(const Vec3& euler_rad);

inline Vec3 body_to_world(const Vec3& euler_rad, const Vec3& v_body) {
  return rotation_from_euler(euler_rad) * v_body;
}
inline Vec3 world_to_body(const Vec3& euler_rad, const Vec3& v_world) {
  return rotation_from_euler(euler_rad).transpose() * v_world;
}

// A horizontal world vector expressed in the yaw-only frame (x along the heading, y to its left).
Vec2 world_to_heading(double yaw_rad, const Vec2& v_world);
Vec2 heading_to_world(double yaw_rad, const Vec2& v_heading);

}  // namespace uav::math
