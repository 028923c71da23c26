// Rotor geometry shared by the dynamics (which applies the forces) and the controller's mixer
// (which inverts them). X configuration, body frame FLU, arm length L from the centre:
//   rotor 0 front-right (+x, -y), spins CCW seen from above
//   rotor 1 rear-left   (-x, +y), spins CCW
//   rotor 2 front-left  (+x, +y), spins CW
//   rotor 3 rear-right  (-x, -y), spins CW
// Each rotor pushes T_i along body +z at its position and, spinning, reacts on the body with a
// torque -spin_i * c * T_i about body z, where c = k_tau / k_f [m] (report section 2.4).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>

namespace uav {

struct RotorGeometry {
  std::array<Eigen::Vector3d, 4> position_m;  // body frame
  std::array<int, 4> spin;                    // +1 CCW (angular velocity +z), -1 CW

  static RotorGeometry x_configuration(double arm_length_m) {
    const double a = arm_length_m / std::sqrt(2.0);
    RotorGeometry g;
    g.position_m = {Eigen::Vector3d(a, -a, 0), Eigen::Vector3d(-a, a, 0), Eigen::Vector3d(a, a, 0),
                    Eigen::Vector3d(-a, -a, 0)};
    g.spin = {+1, +1, -1, -1};
    return g;
  }

  // Maps rotor thrusts [N] to (collective thrust [N], tau_x, tau_y, tau_z [N m]) in the body frame.
  Eigen::Matrix4d allocation(double torque_per_thrust_m) const {
    Eigen::Matrix4d a;
    for (int i = 0; i < 4; ++i) {
      a(0, i) = 1.0;
      a(1, i) = position_m[i].y();   // r x (0, 0, T): x component = y T
      a(2, i) = -position_m[i].x();  // y component = -x T
      a(3, i) = -spin[i] * torque_per_thrust_m;
    }
    return a;
  }
};

}  // namespace uav
