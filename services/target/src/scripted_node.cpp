#include "scripted_node.hpp"

#include "target/scripted.hpp"
#include "uav/convert.hpp"
#include "uav/dds.hpp"
#include "uav/lockstep.hpp"

namespace uav::target {

const char* kScriptedHelp =
    "uav_target_scripted: the walking person of scenario 1, on a line or a sine.\n"
    "  reads   sim/clock (each tick)\n"
    "  writes  target/state (each tick), target/path (latched), sim/ack (lockstep)\n"
    "  The target is a function of simulation time only; it never waits for another input.\n";

void run_scripted_node(const ServiceOptions& o) {
  const Scenario& s = o.scenario;
  const std::uint32_t id = s.run.vehicle_id;
  const double walk_m = s.target.speed_mps * s.run.duration_s + 10.0;
  const ScriptedTarget target(s.target, walk_m);

  dds::Participant participant(o.domain, "target", o.qos_file);
  dds::Reader<msg::SimClock> clock(participant, "control");
  dds::Writer<msg::TargetState> state(participant, "control");
  dds::Writer<msg::TargetPath> path(participant, "latched");
  lockstep::Acknowledger ack(participant, "target", id);

  lockstep::Readiness ready("target", s.services);
  ready.reader(clock);
  ready.writer(state);
  ready.writer(ack.writer());
  ready.wait(s.run.ready_timeout_s);

  msg::TargetPath path_msg;
  path_msg.vehicle_id(id);
  path_msg.tick(-1);
  path_msg.planner(s.target.kind == TargetKind::kSine ? "sine" : "line");
  path_msg.seed(s.target.seed);
  for (const auto& p : target.path(std::min(walk_m, 4000.0), 0.05)) {
    path_msg.x_m().push_back(p.x());
    path_msg.y_m().push_back(p.y());
  }
  path.write(path_msg);
  ack.send(-1);

  const bool lockstep = s.run.mode == TimeMode::kLockstep;
  bool done = false;
  while (!done && !dds::stop_requested()) {
    dds::wait_until([&] { return clock.latest().has_value(); }, std::chrono::seconds(1));
    for (const auto& c : clock.take_all()) {
      if (c.end_of_run()) {
        done = true;
        break;
      }
      TargetSample t = target.at(c.time_s());
      t.tick = c.tick();
      msg::TargetState m = to_msg(t, id);
      state.write(m);
      if (lockstep) ack.send(c.tick());
    }
  }
  lockstep::flush_all(2.0, state, path, ack.writer());
}

}  // namespace uav::target
