#include "target/step.hpp"

#include <utility>

namespace uav::target {

Step::Step(const Scenario& s, std::size_t vehicle, PersonAt at)
    : at_(std::move(at)), person_(s.vehicle_spec(vehicle).person) {}

StepOutputs Step::step(const StepInputs&, const TickInfo& t) {
  StepOutputs out;
  out.state = at_(person_, t.time_s);
  out.state.tick = t.tick;
  out.state.time_s = t.time_s;
  return out;
}

}  // namespace uav::target
