// The target role's DDS side, shared by both target executables: once the paths are known (on_open
// of the subclass, a path per person of the run), publish each vehicle's person's path latched,
// then answer every sim/clock tick with each vehicle's person's state at that time (the other
// people, the walkers, are the world role's: services/world).
// The target is a function of simulation time only: it never waits for anything but the clock.
#pragma once

#include <string>
#include <vector>

#include "target/step.hpp"
#include "uav/convert.hpp"
#include "uav/service.hpp"

namespace uav::target {

class TargetService : public service::Service {
 public:
  explicit TargetService(const ServiceOptions& o)
      : Service("target", o, service::Kind::kTicking),
        steps_(per_vehicle<Step>([this](std::size_t i) {
          return Step(scenario(), i, [this](std::size_t p, double t) { return at(p, t); });
        })) {}

 protected:
  // Person p (Scenario::person) at simulation time t [s] (tick and time_s are set by the caller).
  virtual TargetSample at(std::size_t person, double time_s) const = 0;
  // Publishes person p's path (latched) as the path of each vehicle that follows that person; a
  // longer path is decimated evenly to the IDL bound, ends kept.
  void publish_path(std::size_t person, const std::vector<math::Vec2>& path,
                    const std::string& planner);

 private:
  void step(const service::TickInfo& t) override;

  service::Input<msg::SimClock>& clock_ =
      input<msg::SimClock>(service::Tick::kCurrent, service::Need::kRequired, "each tick");
  service::Output<msg::TargetState>& state_ = answer<msg::TargetState>("each tick: its answer");
  service::Output<msg::TargetPath>& path_ = output<msg::TargetPath>("latched, once");
  std::vector<Step> steps_;  // per vehicle
};

}  // namespace uav::target
