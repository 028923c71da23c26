// The world role's tick (uav_world, and uav_world_shadow for the swap test): what the world is.
// The DDS node, the composed process and uav_floor all call this, so the three cannot drift.
//
// Once, before readiness: the static world, the scenario's obstacles (and map_file) rasterised
// into the OctoMap (map()), which the node publishes latched on world/octomap. Each tick k: the
// walkers at the tick's time, written on world/walkers tagged k: the world's answer to the tick.
// The sensors (beams), the detector (occlusion) and the dynamics (contacts) read them as kCurrent
// inputs, the recorder (clearance) every sample: everyone sees the walkers this role moves.
//
// Reads (lockstep): sim/clock of tick k; a mover that needs the vehicles (ShadowMover) also
// vehicle/state of tick k. Writes world/walkers of tick k (an empty list in a world without
// walkers: the answer still comes), once a tick for the run (a world topic).
#pragma once

#include <octomap/OcTree.h>

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "uav/scenario.hpp"
#include "uav/types.hpp"
#include "uav/walkers.hpp"

namespace uav::world {

struct StepInputs {
  std::vector<VehicleSample> vehicles;  // tick k, every vehicle in the run's order (movers that
                                        // need them; empty otherwise)
};

struct StepOutputs {
  WalkersSample walkers;  // tick k
};

// Moves the walkers: the walkers of a tick from its time and, for a mover that reacts to them,
// the vehicles of the tick.
class Mover {
 public:
  virtual ~Mover() = default;
  virtual std::vector<WalkerSample> walkers(const StepInputs& in, double time_s) = 0;
  // Whether walkers() reads StepInputs::vehicles (the node then reads vehicle/state).
  virtual bool needs_vehicles() const { return false; }
};

// The scenario's walkers on their paths (world.walkers, uav/walkers.hpp): the default.
class ScenarioMover final : public Mover {
 public:
  explicit ScenarioMover(const WorldConfig& world);
  std::vector<WalkerSample> walkers(const StepInputs& in, double time_s) override;

 private:
  std::vector<WalkerPath> paths_;
};

// The swap test's world: the scenario's walkers and, from `from_s` on, one more (the last, index
// world.walkers.size()) standing wherever the first vehicle is at each tick, a cylinder of
// `radius_m` reaching `above_m` over the vehicle's centre, moving with its horizontal velocity.
// Every consumer that sees it must tell: the beams hit it at the hull (its radius is wider than
// a hull's, so they start inside it), the detector is blind through it, and the dynamics tells a
// walker crash on the tick it appears.
class ShadowMover final : public Mover {
 public:
  ShadowMover(const WorldConfig& world, double from_s, double radius_m = 0.6, double above_m = 1.0);
  std::vector<WalkerSample> walkers(const StepInputs& in, double time_s) override;
  bool needs_vehicles() const override { return true; }

 private:
  ScenarioMover scenario_;
  double from_s_, radius_m_, above_m_;
};

// The time the shadow walker appears in a scenario: half the run, after the settling.
double shadow_start_s(const Scenario& s);

class Step {
 public:
  explicit Step(std::unique_ptr<Mover> mover);
  StepOutputs step(const StepInputs& in, const TickInfo& t);
  bool needs_vehicles() const { return mover_->needs_vehicles(); }

 private:
  std::unique_ptr<Mover> mover_;
};

// The static world of a scenario: its obstacles (and map_file) rasterised (uav/world.hpp).
std::unique_ptr<octomap::OcTree> map(const Scenario& s);

}  // namespace uav::world
