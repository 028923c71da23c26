// uav_target_scripted: the target role of scenario 1, a person walking a line or a sine.
#include <vector>

#include "target/scripted.hpp"
#include "target_service.hpp"

namespace uav::target {
namespace {

const char* kAbout =
    "uav_target_scripted: the walking person of scenario 1, on a line or a sine.\n"
    "The target is a function of simulation time only; it never waits for another input.\n";

class ScriptedService final : public TargetService {
 public:
  explicit ScriptedService(const ServiceOptions& o) : TargetService(o) {
    for (std::size_t p = 0; p < scenario().people_count(); ++p) {
      if (scenario().person(p).kind == TargetKind::kPlanner) {
        throw std::runtime_error(scenario().file +
                                 ": target.type = planner: uav_target_scripted walks a line or a "
                                 "sine only (use uav_target_planner)");
      }
    }
  }

 private:
  void on_open() override {
    const Scenario& s = scenario();
    for (std::size_t p = 0; p < s.people_count(); ++p) {
      const TargetConfig& person = s.person(p);
      const double walk_m = person.speed_mps * s.run.duration_s + 10.0;
      walkers_.emplace_back(person, walk_m);
      publish_path(p, walkers_.back().path(std::min(walk_m, 400.0), 0.05),
                   person.kind == TargetKind::kSine ? "sine" : "line");
    }
  }
  TargetSample at(std::size_t person, double time_s) const override {
    return walkers_.at(person).at(time_s);
  }

  std::vector<ScriptedTarget> walkers_;  // per person
};

}  // namespace
}  // namespace uav::target

namespace uav::target {
service::Factory scripted_factory() {
  return service::factory_of<ScriptedService>("uav_target_scripted", kAbout);
}
}  // namespace uav::target
