#include "dynamics/rigid_body.hpp"

// Compiled with NDEBUG set as the installed Simbody was (see the CMakeLists): its State classes
// change layout with NDEBUG.
#include <Simbody.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "uav/rotors.hpp"

namespace uav::dynamics {
namespace {

bool finite(const math::Vec3& v) { return v.allFinite(); }

SimTK::Vec3 to_simtk(const math::Vec3& v) { return {v.x(), v.y(), v.z()}; }
math::Vec3 to_eigen(const SimTK::Vec3& v) { return {v[0], v[1], v[2]}; }

SimTK::Rotation rotation_to_simtk(const math::Mat3& r) {
  // Through a quaternion, which the Rotation normalises: the result is exactly orthonormal even
  // if the matrix carries rounding errors.
  const Eigen::Quaterniond q(r);
  return SimTK::Rotation(SimTK::Quaternion(q.w(), q.x(), q.y(), q.z()));
}

math::Mat3 rotation_to_eigen(const SimTK::Rotation& r) {
  const SimTK::Mat33& a = r.asMat33();
  math::Mat3 m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m(i, j) = a(i, j);
  }
  return m;
}

// The rotors and the test wrench. The inputs live in discrete state variables rather than in
// this object: changing one through the State invalidates the cached forces (so the integrator can
// never reuse forces computed with an old command), and a copy of the State is then a complete
// description of the simulation, which keeps two identically driven bodies bit-identical.
//
// Beyond the ideal plant, RotorPy's model term for term (rotorpy/vehicles/multirotor.py,
// Multirotor.compute_body_wrench and _s_dot_fn; each off at its default of 0, which leaves the
// forces bit for bit as without it):
// - the motor lag on the rotor speeds, dw/dt = (w_cmd - w) / tau_m, solved exactly under the held
//   command, w(t) = w_cmd + (w_0 - w_cmd) e^-(t-t_0)/tau_m (w_0 the speeds when the command last
//   changed, at t_0), so a step stays a function of the state and the inputs; thrust k_f w^2;
// - with v_b the body airspeed and v_i = v_b + omega x r_i the airspeed at hub i: the rotor drag
//   H_i = -w_i diag(k_d, k_d, k_z) v_i at the hub (so with its moment r_i x H_i), the
//   translational lift k_h (v_i,x^2 + v_i,y^2) added to the rotor's thrust, the flapping moment
//   -k_flap w_i (v_i x e_z), and the parasitic drag -|v_b| diag(c_D) v_b at the centre of mass;
// - and, not RotorPy's, a linear body drag -k v_b per body axis.
// The reaction torque of rotor i is k_tau w_i^2 (the lift does not add to it).
class RotorForces : public SimTK::Force::Custom::Implementation {
 public:
  RotorForces(const SimTK::GeneralForceSubsystem& forces, const SimTK::MobilizedBody& body,
              const RotorGeometry& geometry, const VehicleConfig& c)
      : forces_(forces),
        body_(body),
        torque_per_thrust_m_(c.torque_per_thrust_m()),
        tau_s_(c.motor_time_constant_s),
        thrust_coefficient_(c.thrust_coefficient),
        drag_linear_(to_simtk(math::Vec3(c.drag_linear[0], c.drag_linear[1], c.drag_linear[2]))),
        drag_quadratic_(
            to_simtk(math::Vec3(c.drag_quadratic[0], c.drag_quadratic[1], c.drag_quadratic[2]))),
        rotor_drag_(c.rotor_drag_kd, c.rotor_drag_kd, c.rotor_drag_kz),
        lift_kh_(c.translational_lift_kh),
        flap_kflap_(c.flapping_moment_kflap),
        ground_effect_(c.ground_effect),
        rotor_radius_m_(c.rotor_radius_m) {
    for (int i = 0; i < 4; ++i) {
      station_b_[i] = to_simtk(geometry.position_m[i]);
      spin_[i] = geometry.spin[i];
    }
    air_ = c.feels_air();
  }

  void realizeTopology(SimTK::State& s) const override {
    // Stage Dynamics: a change of input invalidates forces and accelerations, not the kinematics.
    thrust_index_ = forces_.allocateDiscreteVariable(s, SimTK::Stage::Dynamics,
                                                     new SimTK::Value<SimTK::Vec4>(SimTK::Vec4(0)));
    lag_start_index_ = forces_.allocateDiscreteVariable(
        s, SimTK::Stage::Dynamics, new SimTK::Value<SimTK::Vec4>(SimTK::Vec4(0)));
    lag_time_index_ = forces_.allocateDiscreteVariable(s, SimTK::Stage::Dynamics,
                                                       new SimTK::Value<SimTK::Real>(0.0));
    force_world_index_ = forces_.allocateDiscreteVariable(
        s, SimTK::Stage::Dynamics, new SimTK::Value<SimTK::Vec3>(SimTK::Vec3(0)));
    torque_body_index_ = forces_.allocateDiscreteVariable(
        s, SimTK::Stage::Dynamics, new SimTK::Value<SimTK::Vec3>(SimTK::Vec3(0)));
    wind_index_ = forces_.allocateDiscreteVariable(s, SimTK::Stage::Dynamics,
                                                   new SimTK::Value<SimTK::Vec3>(SimTK::Vec3(0)));
  }

  // The loads of the rotors and the air, body frame: each rotor's force at its hub, a force at
  // the centre of mass and a pure torque (the reaction torques and the flapping moments).
  struct Loads {
    SimTK::Vec3 hub_force_b[4];
    SimTK::Vec3 centre_force_b = SimTK::Vec3(0);
    SimTK::Vec3 torque_b = SimTK::Vec3(0);
  };

  // Rotor i's thrust is k_f w_i^2 (without a lag exactly the command), along body z at its hub;
  // with the air terms the lift and the rotor drag join it. Shared by calcForce() and the test's
  // wrench.
  Loads loads(const SimTK::State& s) const {
    Loads out;
    const SimTK::Rotation& r_gb = body_.getBodyRotation(s);
    const SimTK::Vec3& origin_g = body_.getBodyOriginLocation(s);
    // The rotor speeds once per evaluation: the lag's thrust and the air terms both use them.
    const bool lag = tau_s_ > 0.0;
    const SimTK::Vec4 speed = air_ || lag ? rotor_speeds(s) : SimTK::Vec4(0);
    const SimTK::Vec4 thrust = lag ? thrust_of(speed) : thrust_n(s);
    SimTK::Vec3 v_b(0), omega_b(0);
    if (air_) {
      // The air acts on the velocity through it: the body's less the wind's.
      v_b = ~r_gb * (body_.getBodyOriginVelocity(s) - wind_world(s));
      omega_b = ~r_gb * body_.getBodyAngularVelocity(s);
    }
    double torque_z_b = 0.0;
    for (int i = 0; i < 4; ++i) {
      double t = thrust[i];
      SimTK::Vec3 h_b(0);
      if (air_) {
        const SimTK::Vec3 v_i = v_b + omega_b % station_b_[i];  // airspeed at the hub
        t += lift_kh_ * (v_i[0] * v_i[0] + v_i[1] * v_i[1]);
        for (int a = 0; a < 3; ++a) h_b[a] = -speed[i] * rotor_drag_[a] * v_i[a];
        // -k_flap w_i (v_i x e_z), with v_i x e_z = (v_i,y, -v_i,x, 0)
        out.torque_b += -flap_kflap_ * speed[i] * SimTK::Vec3(v_i[1], -v_i[0], 0.0);
      }
      if (ground_effect_) {
        // Cheeseman-Bennett at the hub's height, floored at R / 2 (factor 4/3 at most).
        const double z = std::max((origin_g + r_gb * station_b_[i])[2], rotor_radius_m_ / 2.0);
        const double ratio = rotor_radius_m_ / (4.0 * z);
        t /= 1.0 - ratio * ratio;
      }
      out.hub_force_b[i] = air_ ? SimTK::Vec3(0, 0, t) + h_b : SimTK::Vec3(0, 0, t);
      torque_z_b += -spin_[i] * torque_per_thrust_m_ * thrust[i];
    }
    out.torque_b[2] += torque_z_b;
    if (air_) {
      const double airspeed = v_b.norm();
      for (int a = 0; a < 3; ++a) {
        out.centre_force_b[a] = -drag_linear_[a] * v_b[a] - airspeed * drag_quadratic_[a] * v_b[a];
      }
    }
    return out;
  }

  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& body_forces,
                 SimTK::Vector_<SimTK::Vec3>& /*particle_forces*/,
                 SimTK::Vector& /*mobility_forces*/) const override {
    const SimTK::Rotation& r_gb = body_.getBodyRotation(s);
    const SimTK::Vec3 axis_g = r_gb.z();  // body +z in the world frame: every rotor pushes along it
    const Loads l = loads(s);
    for (int i = 0; i < 4; ++i) {
      // Applied at the rotor, so the moment arm produces the roll and pitch torques physically
      // instead of through a hand-written allocation matrix.
      const SimTK::Vec3 f_g = air_ ? r_gb * l.hub_force_b[i] : l.hub_force_b[i][2] * axis_g;
      body_.applyForceToBodyPoint(s, station_b_[i], f_g, body_forces);
    }
    const SimTK::Vec3 torque_b = l.torque_b + torque_body_nm(s);
    body_.applyBodyTorque(s, r_gb * torque_b, body_forces);
    // The body origin is the centre of mass, so this force adds no torque.
    body_.applyForceToBodyPoint(s, SimTK::Vec3(0), force_world_n(s), body_forces);
    if (air_) body_.applyForceToBodyPoint(s, SimTK::Vec3(0), r_gb * l.centre_force_b, body_forces);
  }

  // The rotors' and the air's force and moment about the centre of mass, body frame.
  void wrench_b(const SimTK::State& s, SimTK::Vec3& force_b, SimTK::Vec3& moment_b) const {
    const Loads l = loads(s);
    force_b = l.centre_force_b;
    moment_b = l.torque_b;
    for (int i = 0; i < 4; ++i) {
      force_b += l.hub_force_b[i];
      moment_b += station_b_[i] % l.hub_force_b[i];
    }
  }

  // Thrust and wrench do no work that a potential could describe.
  SimTK::Real calcPotentialEnergy(const SimTK::State& /*s*/) const override { return 0.0; }

  const SimTK::Vec4& thrust_n(const SimTK::State& s) const {
    return forces_.getDiscreteVariable(s, thrust_index_).getValue<SimTK::Vec4>();
  }
  const SimTK::Vec3& force_world_n(const SimTK::State& s) const {
    return forces_.getDiscreteVariable(s, force_world_index_).getValue<SimTK::Vec3>();
  }
  const SimTK::Vec3& torque_body_nm(const SimTK::State& s) const {
    return forces_.getDiscreteVariable(s, torque_body_index_).getValue<SimTK::Vec3>();
  }
  const SimTK::Vec3& wind_world(const SimTK::State& s) const {
    return forces_.getDiscreteVariable(s, wind_index_).getValue<SimTK::Vec3>();
  }
  void set_wind(SimTK::State& s, const SimTK::Vec3& wind_g) const {
    forces_.updDiscreteVariable(s, wind_index_).updValue<SimTK::Vec3>() = wind_g;
  }
  // The rotor speeds at the state's time [rad/s]: the command's, or with a motor lag on their
  // way to it.
  SimTK::Vec4 rotor_speeds(const SimTK::State& s) const {
    const SimTK::Vec4 command = commanded_speeds(s);
    if (!(tau_s_ > 0.0)) return command;
    const SimTK::Vec4& start =
        forces_.getDiscreteVariable(s, lag_start_index_).getValue<SimTK::Vec4>();
    const SimTK::Real t0 = forces_.getDiscreteVariable(s, lag_time_index_).getValue<SimTK::Real>();
    const double decay = std::exp(-(s.getTime() - t0) / tau_s_);
    return command + (start - command) * decay;
  }
  // k_f w^2 per rotor.
  SimTK::Vec4 thrust_of(const SimTK::Vec4& w) const {
    SimTK::Vec4 t;
    for (int i = 0; i < 4; ++i) t[i] = thrust_coefficient_ * w[i] * w[i];
    return t;
  }
  void set_thrust_n(SimTK::State& s, const SimTK::Vec4& thrust) const {
    // The lag starts again from the speeds the rotors have now.
    if (tau_s_ > 0.0) set_lag_start(s, rotor_speeds(s));
    forces_.updDiscreteVariable(s, thrust_index_).updValue<SimTK::Vec4>() = thrust;
  }
  // With a motor lag: the rotors spin at `speed` now, on their way to the held command.
  void set_rotor_speeds(SimTK::State& s, const SimTK::Vec4& speed) const {
    set_lag_start(s, speed);
  }
  void set_wrench(SimTK::State& s, const SimTK::Vec3& force_g, const SimTK::Vec3& torque_b) const {
    forces_.updDiscreteVariable(s, force_world_index_).updValue<SimTK::Vec3>() = force_g;
    forces_.updDiscreteVariable(s, torque_body_index_).updValue<SimTK::Vec3>() = torque_b;
  }

 private:
  // w_cmd,i = sqrt(T_cmd,i / k_f): the command is a thrust, already within [0, the limit].
  SimTK::Vec4 commanded_speeds(const SimTK::State& s) const {
    const SimTK::Vec4& command = thrust_n(s);
    SimTK::Vec4 w;
    for (int i = 0; i < 4; ++i) w[i] = std::sqrt(std::max(command[i], 0.0) / thrust_coefficient_);
    return w;
  }
  void set_lag_start(SimTK::State& s, const SimTK::Vec4& speed) const {
    forces_.updDiscreteVariable(s, lag_start_index_).updValue<SimTK::Vec4>() = speed;
    forces_.updDiscreteVariable(s, lag_time_index_).updValue<SimTK::Real>() = s.getTime();
  }

  const SimTK::GeneralForceSubsystem& forces_;
  SimTK::MobilizedBody body_;
  double torque_per_thrust_m_;
  double tau_s_;               // motor time constant (0: none)
  double thrust_coefficient_;  // k_f: w = sqrt(T / k_f)
  SimTK::Vec3 drag_linear_, drag_quadratic_, rotor_drag_;
  double lift_kh_, flap_kflap_;
  bool air_ = false;  // any term through which the air acts
  bool ground_effect_ = false;
  double rotor_radius_m_ = 0.0;
  SimTK::Vec3 station_b_[4];
  int spin_[4] = {0, 0, 0, 0};
  // Set once when the system's topology is realised (hence mutable: realizeTopology is const).
  mutable SimTK::DiscreteVariableIndex thrust_index_;
  mutable SimTK::DiscreteVariableIndex lag_start_index_;
  mutable SimTK::DiscreteVariableIndex lag_time_index_;
  mutable SimTK::DiscreteVariableIndex force_world_index_;
  mutable SimTK::DiscreteVariableIndex torque_body_index_;
  mutable SimTK::DiscreteVariableIndex wind_index_;
};

void validate(const VehicleConfig& c) {
  const auto& j = c.inertia_kgm2;
  if (!(c.mass_kg > 0.0) || !std::isfinite(c.mass_kg)) {
    throw std::invalid_argument("RigidBody: mass must be positive, got " +
                                std::to_string(c.mass_kg));
  }
  for (double v : j) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw std::invalid_argument("RigidBody: principal inertias must be positive");
    }
  }
  // Any real mass distribution satisfies the triangle inequality on its principal moments.
  if (j[0] > j[1] + j[2] || j[1] > j[0] + j[2] || j[2] > j[0] + j[1]) {
    throw std::invalid_argument("RigidBody: principal inertias violate the triangle inequality");
  }
  if (!(c.max_motor_thrust_n >= 0.0) || !std::isfinite(c.max_motor_thrust_n)) {
    throw std::invalid_argument("RigidBody: max_motor_thrust_n must be >= 0");
  }
  for (double v : c.initial_position_m) {
    if (!std::isfinite(v)) throw std::invalid_argument("RigidBody: initial position not finite");
  }
  if (!std::isfinite(c.initial_yaw_rad)) {
    throw std::invalid_argument("RigidBody: initial yaw not finite");
  }
  if (!std::isfinite(c.torque_per_thrust_m())) {
    throw std::invalid_argument("RigidBody: k_tau / k_f must be finite");
  }
}

// The ground: contact spheres on the vehicle against the half space z < 0, each a Simbody
// SmoothSphereHalfSpaceForce (Hunt-Crossley with Hertz stiffness, smoothed so that a fixed-step
// integrator meets no discontinuity). Four feet under the rotors carry a vehicle at rest; the rotor
// hubs and the top of the body catch a vehicle that lands tilted or upside down.
struct ContactSphere {
  SimTK::Vec3 centre_b;  // body frame
  double radius_m;
};
constexpr double kFootRadiusM = 0.01;
constexpr double kHubRadiusM = 0.02;
constexpr double kTopRadiusM = 0.03;
// Plane strain modulus [N/m^2]: at rest a 1 kg vehicle sinks about 0.3 mm into the ground, a
// 10 m/s impact about 2 cm. Hunt-Crossley dissipation [s/m]: a 1 m/s touchdown barely bounces.
constexpr double kGroundStiffness = 1.0e7;
constexpr double kGroundDissipation = 2.0;
constexpr double kStaticFriction = 0.8, kDynamicFriction = 0.6, kViscousFriction = 0.0;
constexpr double kFrictionTransitionMps = 0.1;
// The smoothing: the default constant 1e-5 would floor the penetration at 3 mm (a large force at
// zero depth for this stiffness), and the default Hertz smoothing (300 /m) would push 1.7 N per
// foot at 1 cm above the ground. With these the force is below 0.06 N per foot 1 mm above the
// surface, and exactly zero (tanh rounds to -1) from 6.5 mm above it.
constexpr double kSmoothingConstant = 1e-10, kHertzSmoothing = 3000.0,
                 kHuntCrossleySmoothing = 50.0;
// Contact is stiff: within kContactBandM of the ground, a step takes RK4 substeps of at most
// kContactSubstepS. Above the band every contact force is exactly zero and is not evaluated.
constexpr double kContactBandM = 0.02;
constexpr double kContactSubstepS = 0.0005;

std::vector<ContactSphere> contact_spheres(const VehicleConfig& c, const RotorGeometry& geometry) {
  std::vector<ContactSphere> spheres;
  for (int i = 0; i < 4; ++i) {
    const math::Vec3& p = geometry.position_m[i];
    spheres.push_back({SimTK::Vec3(p.x(), p.y(), -(c.gear_height_m - kFootRadiusM)), kFootRadiusM});
  }
  for (int i = 0; i < 4; ++i) spheres.push_back({to_simtk(geometry.position_m[i]), kHubRadiusM});
  spheres.push_back({SimTK::Vec3(0, 0, kTopRadiusM), kTopRadiusM});
  return spheres;
}

}  // namespace

struct RigidBody::Impl {
  explicit Impl(const VehicleConfig& c) : config(c), matter(system), forces(system) {
    validate(c);
    gravity = SimTK::Force::Gravity(forces, matter, SimTK::UnitVec3(0, 0, -1), math::kGravity);

    const SimTK::Body::Rigid body_info(SimTK::MassProperties(
        c.mass_kg, SimTK::Vec3(0),
        SimTK::Inertia(c.inertia_kgm2[0], c.inertia_kgm2[1], c.inertia_kgm2[2])));
    // Free mobilizer with its default quaternion coordinates: no singular attitude anywhere.
    body = SimTK::MobilizedBody::Free(matter.updGround(), SimTK::Transform(), body_info,
                                      SimTK::Transform());

    const RotorGeometry geometry = RotorGeometry::x_configuration(c.arm_length_m);
    auto* rotor_impl = new RotorForces(forces, body, geometry, c);
    const SimTK::Force::Custom rotor_force(forces, rotor_impl);  // takes ownership
    rotors = rotor_impl;

    // The half space's contact side is its frame's +x: turned onto world -z, it is z < 0.
    const SimTK::Transform below_ground(SimTK::Rotation(0.5 * SimTK::Pi, SimTK::YAxis),
                                        SimTK::Vec3(0));
    spheres = contact_spheres(c, geometry);
    for (const ContactSphere& sphere : spheres) {
      SimTK::SmoothSphereHalfSpaceForce contact(forces);
      contact.setParameters(kGroundStiffness, kGroundDissipation, kStaticFriction, kDynamicFriction,
                            kViscousFriction, kFrictionTransitionMps, kSmoothingConstant,
                            kHertzSmoothing, kHuntCrossleySmoothing);
      contact.setContactSphereBody(body);
      contact.setContactSphereLocationInBody(sphere.centre_b);
      contact.setContactSphereRadius(sphere.radius_m);
      contact.setContactHalfSpaceBody(matter.updGround());
      contact.setContactHalfSpaceFrame(below_ground);
      contacts.push_back(contact);
    }

    state = system.realizeTopology();

    if (c.integrator == VehicleConfig::Integrator::kReference) {
      // Runge-Kutta-Merson (4th order, embedded error estimate) with error control rather than
      // a fixed step, restarted on every step(): the accuracy does not depend on the tick rate,
      // and it is deterministic (the internal step sizes are a pure function of the state and
      // the inputs). Interpolation is disabled so that every step() lands exactly on t + dt
      // with a fully integrated state. About 0.15-0.3 ms per step: the yardstick of kFast.
      integrator = std::make_unique<SimTK::RungeKuttaMersonIntegrator>(system);
      integrator->setAccuracy(1e-8);
      integrator->setAllowInterpolation(false);
    } else {
      if (c.physics_substeps < 1 || c.physics_substeps > 1000) {
        throw std::invalid_argument("RigidBody: physics_substeps must be in [1, 1000]");
      }
      const int nq = state.getNQ(), nu = state.getNU();
      y0.resize(nq + nu);
      for (SimTK::Vector& k : k_stage) k.resize(nq + nu);
      body_forces.resize(matter.getNumBodies());
      contact_body_forces.resize(matter.getNumBodies());
      contact_mobility_forces.resize(nu);
      particle_forces.resize(matter.getNumParticles());
      mobility_forces.resize(nu);
      zero_udot.resize(nu);
      zero_udot.setToZero();
    }

    const double yaw = c.initial_yaw_rad;
    body.setQToFitRotation(state, SimTK::Rotation(yaw, SimTK::ZAxis));
    body.setQToFitTranslation(state, SimTK::Vec3(c.initial_position_m[0], c.initial_position_m[1],
                                                 c.initial_position_m[2]));
    system.realize(state, SimTK::Stage::Velocity);
  }

  // The derivative of the state vector y = (q, u) under the held inputs into ydot, by Simbody:
  // the force elements evaluated as the force subsystem would (gravity, then the rotors), the
  // velocity-dependent inertial forces and the mass matrix solve of the free body, and
  // qdot = N(q) u. Operators instead of realize(Acceleration): the same equations with a fifth
  // less stage bookkeeping, which is most of the cost of an evaluation.
  void derivative(SimTK::Vector& ydot) {
    system.realize(state, SimTK::Stage::Velocity);
    gravity.calcForceContribution(state, body_forces, particle_forces, mobility_forces);
    rotors->calcForce(state, body_forces, particle_forces, mobility_forces);
    if (near_ground) {
      // calcForceContribution() zeroes its outputs: each contact into its own, then added.
      for (const SimTK::Force& contact : contacts) {
        contact.calcForceContribution(state, contact_body_forces, particle_forces,
                                      contact_mobility_forces);
        body_forces += contact_body_forces;
      }
    }
    // With udot = 0 the residual is the inertial minus the applied generalised force, so
    // M udot = -residual.
    matter.calcResidualForceIgnoringConstraints(state, mobility_forces, body_forces, zero_udot,
                                                residual);
    residual.negateInPlace();
    matter.multiplyByMInv(state, residual, udot);
    matter.multiplyByN(state, false, state.getU(), qdot);
    const int nq = qdot.size();
    for (int i = 0; i < nq; ++i) ydot[i] = qdot[i];
    for (int i = 0; i < udot.size(); ++i) ydot[nq + i] = udot[i];
  }

  // Classical 4th-order Runge-Kutta in config.physics_substeps equal steps, then the quaternion
  // normalised (the one constraint of a free body). The step sizes are fixed, so a step depends
  // on nothing but the state, the held inputs and dt, like the reference's restart does.
  // Returns false, with the state as it was, when the result is not finite.
  bool fast_step(double dt_s) {
    // Near the ground: the contact forces, in substeps short enough for their stiffness. A
    // function of the state and dt only, so a step stays deterministic.
    near_ground = may_touch_within(dt_s);
    int substeps = static_cast<int>(config.physics_substeps);
    if (near_ground) {
      substeps = std::max(substeps, static_cast<int>(std::ceil(dt_s / kContactSubstepS - 1e-9)));
    }
    const double h = dt_s / substeps;
    const double t0 = state.getTime();
    const int n = y0.size();
    y_start = state.getY();
    for (int sub = 0; sub < substeps; ++sub) {
      y0 = state.getY();
      derivative(k_stage[0]);  // realized kinematics of the previous step are reused here
      const double stage_weight[3] = {0.5 * h, 0.5 * h, h};
      const double t_sub = state.getTime();
      for (int stage = 1; stage < 4; ++stage) {
        SimTK::Vector& y = state.updY();
        const SimTK::Vector& k = k_stage[stage - 1];
        for (int i = 0; i < n; ++i) y[i] = y0[i] + stage_weight[stage - 1] * k[i];
        // A motor lag makes the thrust a function of time: each stage at its own time. Without
        // one the forces do not depend on time, and the time stays put (the cheaper realize).
        if (config.motor_time_constant_s > 0.0) state.updTime() = t_sub + stage_weight[stage - 1];
        derivative(k_stage[stage]);
      }
      SimTK::Vector& y = state.updY();
      for (int i = 0; i < n; ++i) {
        y[i] = y0[i] +
               (h / 6.0) * (k_stage[0][i] + 2.0 * (k_stage[1][i] + k_stage[2][i]) + k_stage[3][i]);
      }
      // The last substep lands exactly on t0 + dt, as the reference does.
      state.updTime() = sub + 1 == substeps ? t0 + dt_s : t0 + (sub + 1) * h;
      system.realize(state, SimTK::Stage::Time);
      matter.normalizeQuaternions(state);
    }
    const SimTK::Vector& y = state.getY();
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(y[i])) {
        state.updY() = y_start;
        state.updTime() = t0;
        return false;
      }
    }
    return true;
  }

  // The lowest point of any contact sphere [m] (below 0: touching the ground).
  double lowest_point_m() const {
    const SimTK::Transform& x_gb = body.getBodyTransform(state);
    double lowest = std::numeric_limits<double>::infinity();
    for (const ContactSphere& sphere : spheres) {
      lowest = std::min(lowest, (x_gb * sphere.centre_b)[2] - sphere.radius_m);
    }
    return lowest;
  }
  // Whether a contact sphere can come within kContactBandM of the ground during a step of dt: no
  // point of the body moves faster than |v| + |w| r_max.
  bool may_touch_within(double dt_s) const {
    const double reach = std::sqrt(2.0) * config.arm_length_m + kHubRadiusM + config.gear_height_m;
    const double speed = body.getBodyOriginVelocity(state).norm() +
                         body.getBodyAngularVelocity(state).norm() * reach;
    return lowest_point_m() - 2.0 * speed * dt_s < kContactBandM;
  }

  VehicleConfig config;
  SimTK::MultibodySystem system;
  SimTK::SimbodyMatterSubsystem matter;
  SimTK::GeneralForceSubsystem forces;
  SimTK::Force::Gravity gravity;
  SimTK::MobilizedBody::Free body;
  const RotorForces* rotors = nullptr;  // owned by the force subsystem
  std::vector<ContactSphere> spheres;
  std::vector<SimTK::Force> contacts;  // handles; the force subsystem owns them
  bool near_ground = true;             // fast: whether this step evaluates the contacts
  // Reference only. The integrator is restarted from `state` on every step(): the inputs held in
  // it may have changed, and a step then depends on nothing but this state and dt.
  std::unique_ptr<SimTK::Integrator> integrator;
  // The authoritative state between steps.
  SimTK::State state;
  bool motors_cut = false;  // disarmed: every thrust zero until armed again
  // Fast only: work space, allocated once.
  SimTK::Vector y_start, y0, k_stage[4], mobility_forces, zero_udot, residual, udot, qdot;
  SimTK::Vector_<SimTK::SpatialVec> body_forces, contact_body_forces;
  SimTK::Vector contact_mobility_forces;
  SimTK::Vector_<SimTK::Vec3> particle_forces;
};

RigidBody::RigidBody(const VehicleConfig& config) : impl_(std::make_unique<Impl>(config)) {}
RigidBody::~RigidBody() = default;
RigidBody::RigidBody(RigidBody&&) noexcept = default;
RigidBody& RigidBody::operator=(RigidBody&&) noexcept = default;

void RigidBody::set_motor_thrusts(const MotorThrusts& thrust_n) {
  Impl& m = *impl_;
  if (m.motors_cut) return;
  SimTK::Vec4 t;
  for (int i = 0; i < 4; ++i) {
    const double v = thrust_n[i];
    t[i] = std::isfinite(v) ? std::clamp(v, 0.0, m.config.max_motor_thrust_n) : 0.0;
  }
  m.rotors->set_thrust_n(m.state, t);
}

void RigidBody::set_rotor_speeds(const std::array<double, 4>& speed_radps) {
  Impl& m = *impl_;
  if (!(m.config.motor_time_constant_s > 0.0)) {
    throw std::logic_error(
        "RigidBody::set_rotor_speeds: without a motor lag the rotors spin at the command's speeds");
  }
  SimTK::Vec4 w;
  for (int i = 0; i < 4; ++i) {
    if (!(speed_radps[i] >= 0.0) || !std::isfinite(speed_radps[i])) {
      throw std::invalid_argument("RigidBody::set_rotor_speeds: speeds must be finite and >= 0");
    }
    w[i] = speed_radps[i];
  }
  m.rotors->set_rotor_speeds(m.state, w);
}

std::array<double, 4> RigidBody::rotor_speeds() const {
  const Impl& m = *impl_;
  const SimTK::Vec4 w = m.rotors->rotor_speeds(m.state);
  return {w[0], w[1], w[2], w[3]};
}

RigidBody::Wrench RigidBody::rotor_wrench_body() const {
  const Impl& m = *impl_;
  m.system.realize(m.state, SimTK::Stage::Velocity);
  SimTK::Vec3 force_b, moment_b;
  m.rotors->wrench_b(m.state, force_b, moment_b);
  return {to_eigen(force_b), to_eigen(moment_b)};
}

void RigidBody::set_external_wrench_for_test(const math::Vec3& force_world_n,
                                             const math::Vec3& torque_body_nm) {
  if (!finite(force_world_n) || !finite(torque_body_nm)) {
    throw std::invalid_argument("RigidBody: external wrench must be finite");
  }
  impl_->rotors->set_wrench(impl_->state, to_simtk(force_world_n), to_simtk(torque_body_nm));
}

void RigidBody::set_wind(const math::Vec3& wind_world_mps) {
  if (!finite(wind_world_mps)) throw std::invalid_argument("RigidBody: wind must be finite");
  impl_->rotors->set_wind(impl_->state, to_simtk(wind_world_mps));
}

void RigidBody::set_state(const VehicleSample& s) {
  if (!finite(s.position_m) || !finite(s.velocity_mps) || !finite(s.euler_rad) ||
      !finite(s.body_rates_radps)) {
    throw std::invalid_argument("RigidBody: set_state needs a finite pose, velocity and rates");
  }
  Impl& m = *impl_;
  const math::Mat3 r_wb = math::rotation_from_euler(s.euler_rad);
  // The Free mobilizer's inboard frame is the world and its outboard frame is the body, so its
  // generalised speeds are the angular and linear velocity in the world frame.
  m.body.setQToFitRotation(m.state, rotation_to_simtk(r_wb));
  m.body.setQToFitTranslation(m.state, to_simtk(s.position_m));
  m.body.setUToFitAngularVelocity(m.state, to_simtk(r_wb * s.body_rates_radps));
  m.body.setUToFitLinearVelocity(m.state, to_simtk(s.velocity_mps));
  m.system.realize(m.state, SimTK::Stage::Velocity);
}

void RigidBody::cut_motors() {
  Impl& m = *impl_;
  m.rotors->set_thrust_n(m.state, SimTK::Vec4(0));
  m.motors_cut = true;
}

void RigidBody::arm_motors() { impl_->motors_cut = false; }

double RigidBody::lowest_point_m() const {
  const Impl& m = *impl_;
  m.system.realize(m.state, SimTK::Stage::Position);
  return m.lowest_point_m();
}

void RigidBody::step(double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("RigidBody::step: dt must be positive and finite, got " +
                                std::to_string(dt_s));
  }
  Impl& m = *impl_;
  if (!m.integrator) {
    const bool finite_result = m.fast_step(dt_s);
    m.system.realize(m.state, SimTK::Stage::Velocity);
    if (!finite_result) {
      throw std::runtime_error(
          "RigidBody::step failed at t = " + std::to_string(m.state.getTime()) +
          ": the integrated state is not finite");
    }
    return;
  }
  const double t_end = m.state.getTime() + dt_s;
  try {
    m.integrator->initialize(m.state);
    // The first call after initialize() may only report the start of a continuous interval;
    // there are no events, so any other status than reaching t_end or the end is transient.
    for (int attempt = 0; attempt < 100; ++attempt) {
      const auto status = m.integrator->stepTo(t_end);
      if (status == SimTK::Integrator::ReachedReportTime) break;
      if (status == SimTK::Integrator::EndOfSimulation) {
        throw std::runtime_error(
            std::string("integrator ended: ") +
            SimTK::Integrator::getTerminationReasonString(m.integrator->getTerminationReason()));
      }
    }
    if (m.integrator->getTime() != t_end) {
      throw std::runtime_error("integrator did not reach the end of the step");
    }
    m.state = m.integrator->getState();
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("RigidBody::step failed at t = ") +
                             std::to_string(m.state.getTime()) + ": " + e.what());
  }
  m.system.realize(m.state, SimTK::Stage::Velocity);
}

VehicleSample RigidBody::state() const {
  const Impl& m = *impl_;
  m.system.realize(m.state, SimTK::Stage::Velocity);  // no-op unless an input was just changed
  const math::Mat3 r_wb = rotation_to_eigen(m.body.getBodyRotation(m.state));
  const math::Vec3 omega_world = to_eigen(m.body.getBodyAngularVelocity(m.state));

  VehicleSample s;
  s.time_s = m.state.getTime();
  s.position_m = to_eigen(m.body.getBodyOriginLocation(m.state));
  s.velocity_mps = to_eigen(m.body.getBodyOriginVelocity(m.state));
  s.euler_rad = math::euler_from_rotation(r_wb);
  s.body_rates_radps = r_wb.transpose() * omega_world;
  s.euler_rates_radps = math::euler_rates_matrix(s.euler_rad) * s.body_rates_radps;
  s.motors_cut = m.motors_cut;
  return s;
}

math::Vec3 RigidBody::angular_momentum_world() const {
  const Impl& m = *impl_;
  m.system.realize(m.state, SimTK::Stage::Velocity);
  // Central momentum: about the system's centre of mass, which is the body's.
  return to_eigen(m.matter.calcSystemCentralMomentum(m.state)[0]);
}

double RigidBody::time_s() const { return impl_->state.getTime(); }

}  // namespace uav::dynamics
