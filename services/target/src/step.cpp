#include "target/step.hpp"

#include <utility>

namespace uav::target {

Step::Step(const Scenario& s, std::size_t vehicle, PersonAt at)
    : at_(std::move(at)), person_(s.vehicle_spec(vehicle).person) {
  if (vehicle == 0) walkers_ = walker_paths(s.world);  // of the world: once a tick
}

StepOutputs Step::step(const StepInputs&, const TickInfo& t) {
  StepOutputs out;
  out.state = at_(person_, t.time_s);
  out.state.tick = t.tick;
  out.state.time_s = t.time_s;
  if (!walkers_.empty()) {
    WalkersSample w;
    w.tick = t.tick;
    w.time_s = t.time_s;
    for (const WalkerPath& p : walkers_) {
      const WalkerState st = p.at(t.time_s);
      w.walkers.push_back(
          {st.position_m, st.velocity_mps, p.walker().radius_m, p.walker().height_m});
    }
    out.walkers = std::move(w);
  }
  return out;
}

}  // namespace uav::target
