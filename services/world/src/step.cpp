#include "world/step.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "uav/world.hpp"

namespace uav::world {

ScenarioMover::ScenarioMover(const WorldConfig& world) : paths_(walker_paths(world)) {}

std::vector<WalkerSample> ScenarioMover::walkers(const StepInputs&, double time_s) {
  return walkers_at(paths_, time_s);
}

ShadowMover::ShadowMover(const WorldConfig& world, double from_s, double radius_m, double above_m)
    : scenario_(world), from_s_(from_s), radius_m_(radius_m), above_m_(above_m) {
  if (world.walkers.size() >= 64) {
    throw std::invalid_argument("world: the shadow walker needs a place: the world has " +
                                std::to_string(world.walkers.size()) +
                                " walkers, as many as world/walkers carries (64)");
  }
}

std::vector<WalkerSample> ShadowMover::walkers(const StepInputs& in, double time_s) {
  std::vector<WalkerSample> out = scenario_.walkers(in, time_s);
  if (time_s >= from_s_ && !in.vehicles.empty()) {
    const VehicleSample& v = in.vehicles.front();
    out.push_back({v.position_m.head<2>(), v.velocity_mps.head<2>(), radius_m_,
                   std::max(0.0, v.position_m.z()) + above_m_});
  }
  return out;
}

double shadow_start_s(const Scenario& s) {
  // On a tick: the first at or after half the run (and after settling).
  const double half = std::max(0.5 * s.run.duration_s, s.run.settle_s);
  const auto k = static_cast<std::int64_t>(std::ceil(half * s.run.rate_hz - 1e-9));
  return static_cast<double>(k) * s.run.dt();
}

Step::Step(std::unique_ptr<Mover> mover) : mover_(std::move(mover)) {
  if (!mover_) throw std::invalid_argument("world: no walker mover");
}

StepOutputs Step::step(const StepInputs& in, const TickInfo& t) {
  StepOutputs out;
  out.walkers.tick = t.tick;
  out.walkers.time_s = t.time_s;
  out.walkers.walkers = mover_->walkers(in, t.time_s);
  return out;
}

std::unique_ptr<octomap::OcTree> map(const Scenario& s) { return build_map(s.world); }

}  // namespace uav::world
