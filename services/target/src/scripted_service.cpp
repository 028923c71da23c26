// uav_target_scripted: the target role of scenario 1, a person walking a line or a sine.
#include <optional>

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
    if (scenario().target.kind == TargetKind::kPlanner) {
      throw std::runtime_error(scenario().file +
                               ": target.type = planner: uav_target_scripted walks a line or a "
                               "sine only (use uav_target_planner)");
    }
  }

 private:
  void on_open() override {
    const Scenario& s = scenario();
    const double walk_m = s.target.speed_mps * s.run.duration_s + 10.0;
    walker_.emplace(s.target, walk_m);
    publish_path(walker_->path(std::min(walk_m, 400.0), 0.05),
                 s.target.kind == TargetKind::kSine ? "sine" : "line");
  }
  TargetSample at(double time_s) const override { return walker_->at(time_s); }

  std::optional<ScriptedTarget> walker_;
};

}  // namespace
}  // namespace uav::target

namespace uav::target {
service::Factory scripted_factory() { return service::factory_of<ScriptedService>("uav_target_scripted", kAbout); }
}  // namespace uav::target
