#include "scripted_node.hpp"

#include "serve.hpp"
#include "target/scripted.hpp"

namespace uav::target {

const char* kScriptedHelp =
    "uav_target_scripted: the walking person of scenario 1, on a line or a sine.\n"
    "  reads   sim/clock (each tick)\n"
    "  writes  target/state (each tick), target/path (latched), sim/ack (lockstep)\n"
    "  The target is a function of simulation time only; it never waits for another input.\n";

void run_scripted_node(const ServiceOptions& o) {
  const Scenario& s = o.scenario;
  if (s.target.kind == TargetKind::kPlanner) {
    throw std::runtime_error(s.file +
                             ": target.type = planner: uav_target_scripted walks a line "
                             "or a sine only (use uav_target_planner)");
  }
  const double walk_m = s.target.speed_mps * s.run.duration_s + 10.0;
  const ScriptedTarget target(s.target, walk_m);
  dds::Participant participant(o.domain, "target", o.qos_file);
  serve(o, participant, target.path(std::min(walk_m, 400.0), 0.05),
        s.target.kind == TargetKind::kSine ? "sine" : "line",
        [&](double t) { return target.at(t); });
}

}  // namespace uav::target
