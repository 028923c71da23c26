#include "dynamics/wind.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "uav/params.hpp"

namespace uav::dynamics {
namespace {

// Taylor's frozen turbulence needs a carrying speed; in a calm the gusts still need a time scale,
// so the speed never drops below this (MIL-F-8785C evaluates the forms at the airspeed).
constexpr double kMinCarrySpeed = 1.0;  // [m/s]

// The second-order Dryden form H(s) = sigma sqrt(L / (pi V)) (1 + sqrt(3) T s) / (1 + T s)^2,
// T = L / V, in a realisation whose stationary covariance is the identity:
//   x' = (A0 / T) x + g w,  A0 = [0 1; -1 -2],  g g^T E[w w^T] = diag(0, 4 / T),  y = C x,
//   C = sigma / 2 [1 sqrt(3)].
// (From the controllable form x' = (A0 / T) x + (0, 1 / T) w, y = K [1 sqrt(3)] x, which has
// (T s - A0)^-1 (0, 1) = (1, T s) / (1 + T s)^2, with the state scaled by sqrt(4 T / pi). The
// white noise's intensity is pi: the Dryden spectra are one-sided in omega, so the variance
// integral (1 / 2 pi) over both sides of |H|^2 q needs q = pi.) Then A0 + A0^T + diag(0, 4) = 0:
// the identity solves the Lyapunov equation, and the output variance is C C^T = sigma^2 / 4 *
// (1 + 3) = sigma^2 exactly, at any T.
struct Discrete2 {
  Eigen::Matrix2d a;  // e^(F dt)
  Eigen::Matrix2d l;  // Cholesky factor of the discrete noise covariance
};

// Van Loan (1978) at a step h: exp([-F, G Q G^T; 0, F^T] h) = [., B12; 0, B22] gives the
// transition e^(F h) = B22^T and the covariance of the noise accumulated over the step,
// int_0^h e^(F s) G Q G^T e^(F^T s) ds = B22^T B12, without integrating anything by hand.
Discrete2 van_loan(const Eigen::Matrix2d& f, const Eigen::Matrix2d& gqg, double h) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Zero();
  m.topLeftCorner<2, 2>() = -f;
  m.topRightCorner<2, 2>() = gqg;
  m.bottomRightCorner<2, 2>() = f.transpose();
  const Eigen::Matrix4d b = (m * h).exp();
  Discrete2 d;
  d.a = b.bottomRightCorner<2, 2>().transpose();
  d.l = d.a * b.topRightCorner<2, 2>();  // the covariance here; factored by the caller
  return d;
}

Discrete2 discretise_lateral(double time_constant_s, double dt_s) {
  Eigen::Matrix2d f;
  f << 0.0, 1.0, -1.0, -2.0;
  f /= time_constant_s;
  Eigen::Matrix2d gqg = Eigen::Matrix2d::Zero();
  gqg(1, 1) = 4.0 / time_constant_s;
  // The block -F grows as e^(dt / T) in Van Loan's exponential, and B22^T B12 then cancels that
  // growth: at dt / T = 50 it loses 5 digits, at 1000 it overflows. So take the exponential at
  // dt / 2^k with dt / (2^k T) <= 1 and double the step k times exactly:
  //   A(2h) = A(h)^2,  Q(2h) = A(h) Q(h) A(h)^T + Q(h)
  // (a sum of positive semidefinite terms: no cancellation).
  int doublings = 0;
  double h = dt_s;
  while (h > time_constant_s) {
    h *= 0.5;
    ++doublings;
  }
  Discrete2 d = van_loan(f, gqg, h);
  Eigen::Matrix2d q = d.l;
  for (int i = 0; i < doublings; ++i) {
    q = d.a * q * d.a.transpose() + q;
    d.a = d.a * d.a;
  }
  q = 0.5 * (q + q.transpose());  // symmetric by construction, up to rounding
  const Eigen::LLT<Eigen::Matrix2d> llt(q);
  if (llt.info() != Eigen::Success) {
    // Q is positive definite for any dt > 0 (the pair F, G is controllable); its smallest
    // eigenvalue ~ (dt / T)^3 / 3 is still resolved at dt / T = 5e-7, the scenario's extreme
    // (1 kHz, L = 2000 m in a calm). Only far beyond that could rounding get here.
    throw std::invalid_argument("wind: the gust filter with time constant " +
                                format_number(time_constant_s) + " s cannot be discretised at dt " +
                                format_number(dt_s) + " s");
  }
  d.l = llt.matrixL();
  return d;
}

}  // namespace

Wind::Wind(const WindConfig& config, double dt_s)
    : mean_(config.mean_mps[0], config.mean_mps[1], config.mean_mps[2]),
      sigma_(config.gust_sigma_mps),
      generator_(config.seed) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("wind: dt must be positive and finite, got " + format_number(dt_s));
  }
  if (!(config.length_horizontal_m > 0.0) || !std::isfinite(config.length_horizontal_m)) {
    throw std::invalid_argument("wind: length_horizontal_m must be positive, got " +
                                format_number(config.length_horizontal_m));
  }
  if (!(config.length_vertical_m > 0.0) || !std::isfinite(config.length_vertical_m)) {
    throw std::invalid_argument("wind: length_vertical_m must be positive, got " +
                                format_number(config.length_vertical_m));
  }
  if (!(sigma_ >= 0.0) || !std::isfinite(sigma_)) {
    throw std::invalid_argument("wind: gust_sigma_mps must not be negative, got " +
                                format_number(sigma_));
  }
  if (!mean_.allFinite()) throw std::invalid_argument("wind: mean_mps must be finite");

  // The gust frame: u along the mean's horizontal direction, v to its left, w up; world x, y
  // when the mean has no horizontal part (then no direction is preferred).
  const math::Vec3 horizontal(mean_.x(), mean_.y(), 0.0);
  const math::Vec3 u = horizontal.norm() > 0.0 ? horizontal.normalized() : math::Vec3::UnitX();
  to_world_.col(0) = u;
  to_world_.col(1) = math::Vec3::UnitZ().cross(u);
  to_world_.col(2) = math::Vec3::UnitZ();

  const double speed = std::max(mean_.norm(), kMinCarrySpeed);
  const double t_u = config.length_horizontal_m / speed;
  const double t_w = config.length_vertical_m / speed;

  // u: H_u = sigma sqrt(2 L / (pi V)) / (1 + T s) is an Ornstein-Uhlenbeck process; with a unit
  // stationary variance its exact step is x' = a x + sqrt(1 - a^2) n, a = e^(-dt / T), and the
  // gust is sigma x. q_u_ holds the variance 1 - a^2 of the step's noise.
  a_u_ = std::exp(-dt_s / t_u);
  q_u_ = 1.0 - a_u_ * a_u_;

  const Discrete2 v = discretise_lateral(t_u, dt_s);  // L_v = L_u
  const Discrete2 w = discretise_lateral(t_w, dt_s);
  a_v_ = v.a;
  l_v_ = v.l;
  a_w_ = w.a;
  l_w_ = w.l;
  c_v_ << 0.5 * sigma_, 0.5 * std::sqrt(3.0) * sigma_;
  c_w_ = c_v_;

  // No spin-up: every realisation has unit stationary covariance, so the first state is a
  // standard normal draw (in the order u, v, w, the order of step()).
  x_u_ = normal();
  x_v_ << normal(), normal();
  x_w_ << normal(), normal();
}

math::Vec3 Wind::velocity() const {
  const math::Vec3 gust(sigma_ * x_u_, c_v_ * x_v_, c_w_ * x_w_);
  return mean_ + to_world_ * gust;
}

void Wind::step() {
  // Five draws a step whatever the configuration, so the sequence depends on the seed alone.
  const double n_u = normal();
  const Eigen::Vector2d n_v(normal(), normal());
  const Eigen::Vector2d n_w(normal(), normal());
  x_u_ = a_u_ * x_u_ + std::sqrt(q_u_) * n_u;
  x_v_ = a_v_ * x_v_ + l_v_ * n_v;
  x_w_ = a_w_ * x_w_ + l_w_ * n_w;
}

double Wind::normal() {
  // As the sensors' noise: 32 random bits to the open interval (0, 1), then Box-Muller (u1 > 0,
  // so the logarithm is finite). mt19937's output is fixed by the standard, this by us.
  const auto uniform = [this] {
    return (static_cast<double>(generator_() & 0xffffffffu) + 0.5) / 4294967296.0;
  };
  const double u1 = uniform();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * math::kPi * u2);
}

}  // namespace uav::dynamics
