// Wind (report 6.2), a world input: a constant mean plus Dryden turbulence (MIL-F-8785C), seeded.
//
// The gusts are three independent shaped white noises, in the frame of the mean wind's horizontal
// direction (u along it, v across it, w up; world x and y when the mean is calm), carried past
// the vehicle at V = max(|mean|, 1 m/s) (Taylor's frozen turbulence; the vehicle's own speed is
// left out, so the wind does not depend on the flight and stays a pure input):
//   H_u(s) = sigma sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
//   H_v(s) = sigma sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)^2, H_w alike
// each discretised exactly at the step dt (the state transition by the matrix exponential, the
// noise covariance by Van Loan's method), so the gusts' standard deviation is sigma and their
// correlation time L / V at any dt. The gust state starts at a draw from its stationary
// distribution: there is no spin-up. Standard normal draws from std::mt19937 by our own
// Box-Muller, as the sensors' noise.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <random>

#include "uav/math.hpp"
#include "uav/scenario.hpp"

namespace uav::dynamics {

class Wind {
 public:
  // Throws std::invalid_argument for a non-positive dt or length scale, or a negative sigma.
  Wind(const WindConfig& config, double dt_s);

  // The wind at the current step, world frame [m/s]; then step() advances it by dt.
  math::Vec3 velocity() const;
  void step();
  const math::Vec3& mean() const { return mean_; }

 private:
  math::Vec3 mean_;
  double sigma_;
  Eigen::Matrix3d to_world_;  // columns: u, v, w directions
  // u: one state; v and w: two each. x_{k+1} = A x_k + chol(Q) n_k; gust = C x.
  double a_u_ = 0.0, q_u_ = 0.0;
  Eigen::Matrix2d a_v_, l_v_, a_w_, l_w_;  // transition and Cholesky factor of the noise covariance
  Eigen::RowVector2d c_v_, c_w_;
  double x_u_ = 0.0;
  Eigen::Vector2d x_v_ = Eigen::Vector2d::Zero(), x_w_ = Eigen::Vector2d::Zero();
  std::mt19937 generator_;
  double normal();
};

}  // namespace uav::dynamics
