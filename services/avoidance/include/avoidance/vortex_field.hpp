// Obstacle avoidance: repulsive + vortex artificial potential field and its stabilising
// heuristics (report sections 4.3-4.6), with two extensions from the report's future work
// (section 6.2), both off by default: moving obstacles and an adaptive influence radius for
// doorways and corridors.
//
// Reads, once per control tick: the vehicle's world position and velocity, the target's pose when
// there is one (for the virtual target of section 2.6), the world x, y points where the
// horizontal proximity beams hit something this tick and, for moving_obstacles, the horizontal
// velocity of the obstacle behind each hit.
// Writes: an AvoidanceSample, i.e. the world-frame avoidance force F (dimensionless), its
// repulsive and vortex parts, the blending weight w, the avoid mode, whether anything was sensed
// and the clearance of the closest hit (the real one, smallest d below, never the look-ahead's).
// Missing inputs:
//   - no hits: nothing is sensed (obstacle_found = false, closest_distance_m = -1), the avoid mode
//     ends, the raw field is zero; with smoothing on, the force decays to zero with the filter's
//     time constant instead of dropping at once.
//   - no target: the rotation direction of the vortex is taken from the vehicle's horizontal
//     velocity (the alternative of section 4.2); when the vehicle is (nearly) at rest as well it is
//     counter-clockwise (rho = +1), the report's choice for a zero cross product.
//   - no velocity for a hit (hit_velocities_mps empty or shorter than hits_m), or a non-finite
//     one: that hit is static.
//   - enabled = false: every force, w and the avoid mode are zero; obstacle_found and
//     closest_distance_m are still reported, so a run without avoidance still records clearance.
// The step is explicit (no clock, no globals): the same inputs and dt give the same outputs bit
// for bit. With moving_obstacles and adaptive_influence off, every output is bit for bit what it
// was before the extensions, whatever hit_velocities_mps holds.
//
// The field, per hit point p_o (vehicle centre q, vehicle velocity v, all horizontal):
//   u_obs = (p_o - q) / |p_o - q|                        unit vector toward the obstacle
//   d     = max(|p_o - q| - drone_radius_m, 0)           surface clearance
//   d'    = d - s, the clearance the field acts on: s = 0 for a static hit, the look-ahead shift
//           of a moving one (below); s <= d, so d' >= 0.
//   sigma = clamp((D0 - max(d', d_min)) / (D0 - d_min), 0, 1)       (section 4.3)
//     with d_min = min_distance_m and D0 the tick's influence radius: influence_m, or d0' in a
//     doorway tick (below). 0 at and beyond D0, 1 at and below d_min, continuous at both; the
//     shaped distance max(d', d_min) keeps the force finite at contact.
//   F_rep = -repulsive_gain sigma^3 u_obs                (section 4.3, k_rep)
//   F_vor =  vortex_gain sigma^3 rho u_tan,  u_tan = (-u_y, u_x)   (section 4.4, k_vor)
//     rho = +1 when cross(u_obs, to_target) >= 0, else -1, where to_target is the direction from
//     the vehicle to the virtual target p_t - d_f (cos psi_t, sin psi_t) + l (-sin psi_t, cos
//     psi_t) (section 2.6: the follow point of uav/follow.hpp, where the controller flies). The
//     vortex then turns the vehicle toward the side of the obstacle on which the target lies, with
//     a component along to_target: it goes around, not back. (A moving obstacle may use the
//     behind rule instead, below; a doorway tick has no vortex.)
//   shaping: false (scenario 2, no heuristics) uses the classical law of sections 4.1/4.2 instead:
//   strength (1/r - 1/R) / r^2 in place of sigma^3, on the centre distance r = |p_o - q| - s
//   (floored at kMinHitRange_m) with R = D0 + drone_radius_m. The report writes
//   (1/d - 1/d0) / d^3 times (p - p_o), whose length is d: the same force as ours times the
//   unit vector u_obs. Unbounded near an obstacle; the heuristics' sigma^3 is bounded.
//
// Moving obstacles (moving_obstacles; report 6.2 "account for the velocity vector of moving
// obstacles"). A hit is moving when its obstacle velocity u (hit_velocities_mps, world x, y) has
// |u| > moving_min_speed_mps; every other hit is static and treated exactly as without the
// extension. For a moving hit:
//   - look-ahead: the gap closes at a = max(0, -(u - v) . u_obs) [m/s] (approach_speed; 0 when
//     it opens or stays), and the field acts as if the obstacle were already a moving_lookahead_s
//     further in: s = min(a moving_lookahead_s, d), d' = d - s. d' replaces d everywhere the
//     field looks at a clearance: sigma (or the classical r), the choice of the closest hit, the
//     avoid-mode thresholds d_on / d_off (or D0 without hysteresis) and the blending weight w,
//     so the vehicle starts avoiding, and gives way, earlier against a walker coming at it. A
//     receding or a passing obstacle (a = 0) gets no look-ahead. closest_distance_m stays the
//     real clearance min d.
//   - behind rule: rho is chosen so that the vortex passes behind the obstacle, i.e. the tangent
//     u_tan rho has a negative component along u: rho = -1 when u_tan . u > 0, else +1
//     (behind_rotation_direction). It applies when the obstacle's crossing speed |u_tan . u|
//     exceeds moving_min_speed_mps (the same threshold); an obstacle coming (nearly) straight at
//     the vehicle or straight away from it has no "behind" and keeps the target-side rule, as
//     does every static hit.
//   The damping heuristic is unchanged (the vehicle's own approach speed), with sigma_c taken at
//   the closest hit's d'.
//
// Doorways and corridors (adaptive_influence; report 6.2 "an adaptive influence radius d0").
//   pair: two static hits a, b are a doorway pair (doorway_pair) when
//     (1) the angle between u_a and u_b exceeds 150 degrees (u_a . u_b < kDoorwayCosine): the
//         vehicle is between them. With the 8 beams 45 degrees apart, the two side walls of a
//         passage give pairs at exactly 180 degrees (any yaw), while the nearest non-opposite
//         beam pair is at 135 degrees, e.g. the two faces of one corner one can go round: 150
//         sits between the two and tolerates 30 degrees of non-parallel walls or door jambs. One
//         straight wall at centre distance h can only give two hits more than 150 degrees apart
//         if h < sin(15 deg) range = 0.41 m for the 1.6 m beams (hugging it);
//     (2) the axis u_a - u_b makes at least 45 degrees with to_target (|cos| <= kDoorwayAxisCosine;
//         skipped when to_target is zero): the walls are beside the way forward, not in front of
//         and behind it. An obstacle ahead with a wall behind the vehicle is not a doorway and
//         keeps its vortex, the way round it.
//   c = min over pairs of (d_a + d_b) / 2, the clearance each side when centred between them
//   (ties: the first pair in input order). The tick is a doorway tick when c + adaptive_margin_m
//   < influence_m (walls farther apart than that would not change d0, and the vortex stays).
//   In a doorway tick:
//     D0 = d0' = min(influence_m, max(c + adaptive_margin_m, min_distance_m + kDoorwayMinBand_m))
//       (doorway_influence) for every hit, in sigma and in the classical law. For a 1.3 m door
//       and a 0.35 m radius c = 0.3, so d0' = 0.45 with the default 0.15 margin: centred, each
//       wall is at sigma = 0.75, 5 cm off centre the near one at 1 and the far one at 0.5.
//     F_vor = 0: the raw vortex is zero (with smoothing on, the filtered vortex decays with the
//       filter's time constant): one cannot go round a wall one is between.
//     combine = closest takes the closest hit plus, when that hit is static, the repulsion of the
//       closest static hit (smallest d') forming a doorway pair with it: the wall across. So the
//       two walls push against each other and cancel when centred; the closest hit alone would
//       push the vehicle from one wall to the other. combine = sum is unchanged.
//     doorway damping: with n = (u_a - u_b) / |u_a - u_b| of the pair that gave c and the avoid
//       mode on, F_door = -c_door (v . n) n is added to the repulsive part after the smoothing
//       (beside the damping heuristic, whether that is on or not), with
//         c_door = 2 sqrt(K / g)     (doorway_damping),   K = 2 k_rep |dS/dd| at d = c
//       (doorway_stiffness; S = sigma^3 at D0 = d0': 2 k_rep 3 sigma(c)^2 / (d0' - d_min), 0 where
//       sigma is flat; classical: 2 k_rep (3 / r^4 - 2 / (R r^3)) at r = c + drone_radius_m) and
//       g = the controller's avoidance_accel_gain, given to the field. K is how fast the walls'
//       net push grows per metre off centre, so the centring e'' = -g K e - g c_door e' is
//       critically damped. Without it the walls are a stiff, barely damped spring (sqrt(g K) = 6.4
//       rad/s for the door above) whose smoothing lag pumps energy in: a point mass 10 cm off
//       centre swings into the walls. For that door and g = 3 m/s^2: K = 13.5 per m, c_door = 4.24
//       per m/s.
//   The avoid mode thresholds d_on, d_off, d_soft and the blending weight stay as they are, on
//   the clearances d' (d for every static hit), not scaled with d0'; without hysteresis the mode
//   is on when d'_c < D0 = d0'.
//
// Raw force (combine):
//   closest  the hit with the smallest clearance d' alone (the report's "best obstacle", section
//            4.6; the closest hit is also the strongest, sigma being monotonic). Ties: the first
//            hit in the input. Bounded: |F_rep| <= k_rep, |F_vor| <= k_vor (2 k_rep in a
//            doorway tick, with the wall across).
//   sum      F_rep and F_vor summed over every hit, each with its own rho. Several beams on one
//            wall add up, and hits on both sides of the line to the target cancel their vortex.
//
// Avoid mode (section 4.6), from the closest clearance d'_c (the smallest d'):
//   hysteresis on   turns on when d'_c < d_on, off when d'_c > d_off or nothing is sensed; in
//                   between it keeps its previous state, so a clearance hovering near one
//                   threshold does not chatter.
//   hysteresis off  on exactly when something is sensed with d'_c < D0: the raw field acts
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
//      combine = sum. (The doorway damping above follows it, in a doorway tick only.)
//   3. saturation (section 4.6): each component of the total F = repulsive + vortex is clamped
//      to [-max_force, max_force] (a box, not a disc, as in the report). The repulsive and
//      vortex outputs are not clamped; the filter state is never clamped either. Off: F is the
//      sum as it is.
//   4. blending (section 4.5): w = clamp((d_off - (d'_c + d_soft)) / (d_off - d_on), 0, 1)^3
//      while the avoid mode is on, 0 otherwise: 0 for d'_c >= d_off - d_soft, 1 for
//      d'_c <= d_on - d_soft. Off: w = 0 always, the controller's tracking is never attenuated.
//
// Mapping to the controller (services/controller/include/controller/follow_controller.hpp):
//   a = (1 - tracking_attenuation w) a_track + avoidance_accel_gain R_heading F,
// i.e. w scales the whole tracking acceleration by (1 - k_w w) (the report's sp <- (1 - k_w w) sp)
// and a unit of F is avoidance_accel_gain m/s^2 of push in its world direction.
#pragma once

#include <vector>

#include "uav/follow.hpp"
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
// Doorway pair test (adaptive_influence): two hits are on opposite sides when the angle between
// their directions exceeds 150 degrees (cosine below -cos 30 deg)...
constexpr double kDoorwayCosine = -0.86602540378443865;
// ... and their axis is at least 45 degrees off the way forward (|cos| at most cos 45 deg).
constexpr double kDoorwayAxisCosine = 0.70710678118654752;
// [m] The doorway's d0' is at least this far beyond min_distance_m (a non-empty band).
constexpr double kDoorwayMinBand_m = 1e-3;

struct Input {
  VehicleSample vehicle;
  bool has_target = false;
  TargetSample target;
  std::vector<math::Vec2> hits_m;  // world x, y of the points where beams met an obstacle
  // The velocity of the obstacle of each hit, world x, y (parallel to hits_m; empty or shorter:
  // the rest are static). Used with config.moving_obstacles only.
  std::vector<math::Vec2> hit_velocities_mps;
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

// rho that passes behind an obstacle moving with obstacle_velocity: the tangent
// (-u_y, u_x) rho whose component along the velocity is negative; +1 when it is zero.
int behind_rotation_direction(const math::Vec2& to_obstacle, const math::Vec2& obstacle_velocity);

// a = max(0, -(u - v) . u_obs) [m/s]: how fast the gap to an obstacle moving with u closes for a
// vehicle moving with v (u_obs the unit vector vehicle -> obstacle).
double approach_speed(const math::Vec2& to_obstacle, const math::Vec2& obstacle_velocity,
                      const math::Vec2& vehicle_velocity);

// Whether two hit directions (unit vectors) form a doorway pair: more than 150 degrees apart and,
// unless forward is zero, with their axis to_a - to_b at least 45 degrees off forward.
bool doorway_pair(const math::Vec2& to_a, const math::Vec2& to_b, const math::Vec2& forward);

// d0' = min(influence_m, max(c + adaptive_margin_m, min_distance_m + kDoorwayMinBand_m)) for a
// centred clearance c [m].
double doorway_influence(double centred_clearance_m, const AvoidanceConfig& config);

// K [1/m]: how fast the two walls' net repulsion grows per metre off centre, for a vehicle
// centred in a doorway of centred clearance c (both walls at c, d0' = doorway_influence(c)):
// 2 k_rep |dS/dd| at d = c, S the strength of the law in use (sigma^3 or the classical one).
double doorway_stiffness(double centred_clearance_m, const AvoidanceConfig& config);

// c_door = 2 sqrt(K / g) [1 per m/s]: the viscous gain across a doorway that makes the centring
// by the walls critically damped for a vehicle pushed avoidance_accel_gain g m/s^2 per unit force
// (0 for g <= 0).
double doorway_damping(double centred_clearance_m, const AvoidanceConfig& config,
                       double accel_gain_mps2);

// Horizontal virtual target of section 2.6: the follow point (uav/follow.hpp), where the
// controller takes the vehicle.
math::Vec2 virtual_target(const TargetSample& target, const FollowOffset& follow);

class VortexField {
 public:
  // Its own section, and two inputs of the vehicle it steers: where it follows its person
  // (follow_offset of its controller section) and how hard the controller pushes it per unit
  // of force (controller.avoidance_accel_gain [m/s^2], for the doorway damping; 0: none).
  explicit VortexField(const AvoidanceConfig& config, const FollowOffset& follow = {},
                       double avoidance_accel_gain = ControllerConfig{}.avoidance_accel_gain);

  // One control tick of dt_s seconds (dt_s <= 0 holds the smoothing filter where it is).
  // tick and time_s of the result are those of in.vehicle.
  AvoidanceSample step(const Input& in, double dt_s);

  // Forgets the filter state and the avoid mode, as at construction.
  void reset();

 private:
  AvoidanceConfig config_;
  FollowOffset follow_;
  double avoidance_accel_gain_;
  bool avoid_mode_ = false;
  math::Vec2 repulsive_ = math::Vec2::Zero();  // smoothing filter state, F_rep
  math::Vec2 vortex_ = math::Vec2::Zero();     // smoothing filter state, F_vor
};

}  // namespace uav::avoidance
