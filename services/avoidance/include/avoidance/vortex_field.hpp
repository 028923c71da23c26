// Obstacle avoidance: repulsive + vortex artificial potential field and its stabilising
// heuristics (report sections 4.3-4.6).
//
// Reads, once per control tick: the vehicle's world position and velocity, the target's pose when
// there is one (for the virtual target of section 2.6), and the world x, y points where the
// horizontal proximity beams hit something this tick.
// Writes: an AvoidanceSample, i.e. the world-frame avoidance force F (dimensionless), its
// repulsive and vortex parts, the blending weight w, the avoid mode, whether anything was sensed
// and the clearance of the closest hit.
// Missing inputs:
//   - no hits: nothing is sensed (obstacle_found = false, closest_distance_m = -1), the avoid mode
//     ends, the raw field is zero; with smoothing on, the force decays to zero with the filter's
//     time constant instead of dropping at once.
//   - no target: the rotation direction of the vortex is taken from the vehicle's horizontal
//     velocity (the alternative of section 4.2); when the vehicle is (nearly) at rest as well it is
//     counter-clockwise (rho = +1), the report's choice for a zero cross product.
//   - enabled = false: every force, w and the avoid mode are zero; obstacle_found and
//     closest_distance_m are still reported, so a run without avoidance still records clearance.
// The step is explicit (no clock, no globals): the same inputs and dt give the same outputs bit
// for bit.
//
// The field, per hit point p_o (vehicle centre q, all horizontal):
//   u_obs = (p_o - q) / |p_o - q|                        unit vector toward the obstacle
//   d     = max(|p_o - q| - drone_radius_m, 0)           surface clearance
//   sigma = clamp((d0 - max(d, d_min)) / (d0 - d_min), 0, 1)       (section 4.3)
//     with d0 = influence_m and d_min = min_distance_m: 0 at and beyond d0, 1 at and below d_min,
//     continuous at both; the shaped distance max(d, d_min) keeps the force finite at contact.
//   F_rep = -repulsive_gain sigma^3 u_obs                (section 4.3, k_rep)
//   F_vor =  vortex_gain sigma^3 rho u_tan,  u_tan = (-u_y, u_x)   (section 4.4, k_vor)
//     rho = +1 when cross(u_obs, to_target) >= 0, else -1, where to_target is the direction from
//     the vehicle to the virtual target p_t - d_f (cos psi_t, sin psi_t) + l (-sin psi_t, cos
//     psi_t) (section 2.6, follow_distance_m and lateral_offset_m of the ControllerConfig). The
//     vortex then turns the vehicle toward the side of the obstacle on which the target lies, with
//     a component along to_target: it goes around, not back.
//   shaping: false (scenario 2, no heuristics) uses the classical law of sections 4.1/4.2 instead:
//   strength (1/d - 1/d0) / d^2 on the centre distance d in place of sigma^3. The report writes
//   (1/d - 1/d0) / d^3 times (p - p_o), whose length is d: the same force as ours times the
//   unit vector u_obs. Unbounded near an obstacle; the heuristics' sigma^3 is bounded.
//
// Raw force (combine):
//   closest  the hit with the smallest clearance alone (the report's "best obstacle", section
//            4.6; the closest hit is also the strongest, sigma being monotonic). Ties: the first
//            hit in the input. Bounded: |F_rep| <= k_rep, |F_vor| <= k_vor.
//   sum      F_rep and F_vor summed over every hit, each with its own rho. Several beams on one
//            wall add up, and hits on both sides of the line to the target cancel their vortex.
//
// Avoid mode (section 4.6), from the closest clearance d_c:
//   hysteresis on   turns on when d_c < d_on, off when d_c > d_off or nothing is sensed; in
//                   between it keeps its previous state, so a clearance hovering near one
//                   threshold does not chatter.
//   hysteresis off  on exactly when something is sensed with d_c < d0: the raw field acts
//                   wherever it is non-zero.
// When the avoid mode is off the field contributes nothing this tick: its input to the smoothing
// filter is zero, the damping is zero and w is zero.
//
// Heuristics, in the order they are applied (each switchable, all off is the raw field of
// scenario 2, all on is scenario 3):
//   1. smoothing (section 4.6): F_k = (1 - a) F_{k-1} + a F_k^raw on the repulsive and the vortex
//      parts separately (the total is their sum, the filter being linear). smoothing_factor is the
//      report's alpha per simulation step of kReportStep_s = 50 ms; at another tick dt the filter
//      uses a = 1 - (1 - alpha)^(dt / kReportStep_s), which has the same time constant
//      (-kReportStep_s / ln(1 - alpha): 0.22 s for alpha 0.2, 0.10 s for 0.4) whatever the run's
//      rate. At dt = 50 ms a = alpha, so a step in the raw force reaches 1 - (1 - alpha)^n of
//      its value after n ticks. Off: the parts are the raw parts. alpha = 0 freezes the filter.
//   2. damping (table 5.1 "velocity-projection damping along obstacle direction"): with u_c the
//      direction to the closest hit, sigma_c its activation and v the horizontal velocity,
//        F_damp = -damping_gain (max(0, v . u_c) / kDampingSpeed) sigma_c^3 u_c,
//      added to the repulsive part after the smoothing (it acts on the measured velocity, and
//      filtering it would only delay it). Only the approach speed counts: moving away or along
//      the obstacle adds nothing. kDampingSpeed = 1 m/s makes it dimensionless like the field, so
//      damping_gain is the extra repulsion per m/s of approach: the approach is braked by
//      avoidance_accel_gain damping_gain sigma_c^3 [1/s] times its speed, a viscous term that is
//      zero at d0 and grows as the field does. Always taken from the closest hit, also with
//      combine = sum.
//   3. saturation (section 4.6): each component of the total F = repulsive + vortex is clamped
//      to [-max_force, max_force] (a box, not a disc, as in the report). The repulsive and
//      vortex outputs are not clamped; the filter state is never clamped either. Off: F is the
//      sum as it is.
//   4. blending (section 4.5): w = clamp((d_off - (d_c + d_soft)) / (d_off - d_on), 0, 1)^3
//      while the avoid mode is on, 0 otherwise: 0 for d_c >= d_off - d_soft, 1 for
//      d_c <= d_on - d_soft. Off: w = 0 always, the controller's tracking is never attenuated.
//
// Mapping to the controller (services/controller/include/controller/follow_controller.hpp):
//   a = (1 - tracking_attenuation w) a_track + avoidance_accel_gain R_heading F,
// i.e. w scales the whole tracking acceleration by (1 - k_w w) (the report's sp <- (1 - k_w w) sp)
// and a unit of F is avoidance_accel_gain m/s^2 of push in its world direction.
#pragma once

#include <vector>

#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"

namespace uav::avoidance {

// [s] The report's simulation step, the unit of its per-step smoothing factor.
constexpr double kReportStep_s = 0.05;
// [m/s] Approach speed that makes the damping term equal to damping_gain sigma^3.
constexpr double kDampingSpeed_mps = 1.0;
// [m/s] Below this horizontal speed the velocity has no usable direction (no-target fallback).
constexpr double kMinDirectionSpeed_mps = 0.05;
// [m] A hit closer than this to the vehicle centre has no direction and is ignored.
constexpr double kMinHitRange_m = 1e-6;

struct Input {
  VehicleSample vehicle;
  bool has_target = false;
  TargetSample target;
  std::vector<math::Vec2> hits_m;  // world x, y of the points where beams met an obstacle
};

// sigma(d) of section 4.3 for a surface clearance d [m]: in [0, 1], 0 at and beyond
// influence_m, 1 at and below min_distance_m, linear in between (the field uses its cube).
double activation(double clearance_m, const AvoidanceConfig& config);

// Strength of the classical field of section 4.1 (shaping off): (1/d - 1/d0) / d^2, unbounded.
double classical_strength(double range_m, const AvoidanceConfig& config);

// w of section 4.5 for the closest clearance [m], cubic shaping included, ignoring the avoid mode
// and the blending switch.
double blending_weight(double closest_clearance_m, const AvoidanceConfig& config);

// rho of section 4.4: +1 when the target direction is counter-clockwise of the obstacle
// direction (cross product >= 0, zero included as in the report), -1 otherwise.
int rotation_direction(const math::Vec2& to_obstacle, const math::Vec2& to_target);

// Horizontal virtual target of section 2.6: behind the target by follow_distance_m along its
// heading, lateral_offset_m to its left.
math::Vec2 virtual_target(const TargetSample& target, const ControllerConfig& follow);

class VortexField {
 public:
  VortexField(const AvoidanceConfig& config, const ControllerConfig& follow);

  // One control tick of dt_s seconds (dt_s <= 0 holds the smoothing filter where it is).
  // tick and time_s of the result are those of in.vehicle.
  AvoidanceSample step(const Input& in, double dt_s);

  // Forgets the filter state and the avoid mode, as at construction.
  void reset();

 private:
  AvoidanceConfig config_;
  ControllerConfig follow_;
  bool avoid_mode_ = false;
  math::Vec2 repulsive_ = math::Vec2::Zero();  // smoothing filter state, F_rep
  math::Vec2 vortex_ = math::Vec2::Zero();     // smoothing filter state, F_vor
};

}  // namespace uav::avoidance
