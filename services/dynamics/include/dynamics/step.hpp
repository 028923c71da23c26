// The dynamics role's tick (uav_dynamics, the lockstep master) without its transport: the states
// it publishes at tick k, the commands the rotors hold, the wind, the integration to k+1 and the
// contacts it tells. The DDS node, the composed process and uav_floor all call this, so the three
// cannot drift.
//
// At tick k: publish(k) gives every vehicle's state (stamped with the tick, its time and the
// command its rotors hold, -1 with the motors cut) and the wind held over the step to k+1;
// contacts(k, states, walkers) tells the contacts that began, against the world's map (set_map,
// world/octomap) and walkers of tick k (world/walkers); command(i, thrusts, tick) sets the thrusts
// of the controller's tick (lockstep: on the controller's ticks only, held between them);
// integrate(for_each) steps every body to k+1 (independent systems: any order, same bits) and
// draws the next wind.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "dynamics/rigid_body.hpp"
#include "dynamics/wind.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"
#include "uav/walkers.hpp"
#include "uav/world.hpp"

namespace uav::dynamics {

// world/wind: the wind over the step from tick to tick + 1.
struct WindSample {
  std::int64_t tick = 0;
  double time_s = 0.0;
  math::Vec3 velocity_mps = math::Vec3::Zero();  // mean plus gust, world frame
  math::Vec3 mean_mps = math::Vec3::Zero();
};

struct StepOutputs {
  std::vector<VehicleSample> states;  // per vehicle, in the run's order
  std::optional<WindSample> wind;     // a run with wind
};

// A contact that began (sim/events): "crash" or "touchdown", told by vehicle `vehicle_id`, with
// its fields (what was hit, which one, speed, clearance, position) and a text for people.
using ContactEvent = ContactSample;

class Step {
 public:
  explicit Step(const Scenario& s);
  // The static world the contacts are told against: the world role's map (world/octomap), the
  // recorder's clearance map too. Without one (a run without a world role), no obstacle contacts.
  void set_map(const octomap::OcTree& map);

  std::size_t vehicle_count() const { return vehicles_.size(); }
  // Tick k: every vehicle's state and the wind, which it sets on every body for the step to k+1.
  StepOutputs publish(std::int64_t k);
  // Vehicle i's rotors hold the thrusts of the controller's tick `tick` from now on.
  void command(std::size_t vehicle, const MotorThrusts& thrust_n, std::int64_t tick);
  // Every body to the next tick, each by one call of for_each's job (for_each(n, job) calls
  // job(0) ... job(n - 1), in any order, on any threads); then the next wind.
  void integrate(
      const std::function<void(std::size_t, const std::function<void(std::size_t)>&)>& for_each);
  // The contacts begun by the step to tick k (k > 0), from that tick's states: "crash" for a
  // ground contact faster than vehicle.crash_speed_mps or any obstacle, walker or vehicle contact,
  // else "touchdown". `walkers` are the world's of tick k (world/walkers); a walker contact names
  // the nearest walker (its index there), a vehicle contact the other vehicle (its vehicle_id).
  // With vehicle.crash_ends_flight, a vehicle's first crash ends its flight (wrecked()).
  std::vector<ContactEvent> contacts(std::int64_t k, const std::vector<VehicleSample>& states,
                                     const std::vector<WalkerSample>& walkers = {});
  // Vehicle i's body, for what only realtime does (cutting and arming the motors).
  RigidBody& body(std::size_t vehicle) { return vehicles_[vehicle].body; }
  // Whether vehicle i's flight ended in a crash (vehicle.crash_ends_flight): its motors stay cut
  // whatever comes on control/motors, and it tells no contact more (its fall to the ground is
  // the same crash).
  bool wrecked(std::size_t vehicle) const { return vehicles_[vehicle].wrecked; }

 private:
  struct Vehicle {
    Vehicle(const VehicleConfig& c, std::uint32_t vehicle_id) : body(c), id(vehicle_id) {}
    RigidBody body;
    std::uint32_t id;
    std::int64_t command_tick = -1;  // of the command the rotors hold
    bool on_ground = false, on_obstacle = false, on_walker = false;
    bool wrecked = false;
    bool at_rest = false;  // a wreck on the ground, still: no longer integrated
    // A wreck: the clearance to the map its crash began at, and its newest state no deeper.
    double crash_clearance_m = 0.0;
    VehicleSample rest;
    std::set<std::size_t> touching;  // the other vehicles it is in contact with
    double speed_before = 0.0;
  };
  void end_flight(Vehicle& vehicle);
  void hold_on_obstacle(Vehicle& vehicle, double clearance_m);
  const Scenario& s_;
  std::vector<Vehicle> vehicles_;
  std::optional<world::Clearance> clearance_;  // runs with a world role only
  std::optional<Wind> wind_;                   // runs with wind only
};

}  // namespace uav::dynamics
