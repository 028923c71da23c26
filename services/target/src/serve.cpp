#include "serve.hpp"

#include "uav/convert.hpp"
#include "uav/lockstep.hpp"

namespace uav::target {
namespace {
constexpr std::size_t kMaxPathPoints = 8192;  // the IDL bound of TargetPath
}

void serve(const ServiceOptions& o, dds::Participant& participant,
           const std::vector<math::Vec2>& path, const std::string& planner,
           const std::function<TargetSample(double)>& target_at) {
  const Scenario& s = o.scenario;
  const std::uint32_t id = s.run.vehicle_id;
  dds::Reader<msg::SimClock> clock(participant, "control");
  dds::Writer<msg::TargetState> state(participant, "control");
  dds::Writer<msg::TargetPath> path_writer(participant, "latched");
  lockstep::Acknowledger ack(participant, "target", id);

  msg::TargetPath path_msg;
  path_msg.vehicle_id(id);
  path_msg.tick(-1);
  path_msg.planner(planner);
  path_msg.seed(s.target.seed);
  // A longer path is decimated evenly to fit the bound; its ends are kept.
  const std::size_t stride = path.size() / kMaxPathPoints + 1;
  for (std::size_t i = 0; i < path.size(); i += stride) {
    path_msg.x_m().push_back(path[i].x());
    path_msg.y_m().push_back(path[i].y());
  }
  if (!path.empty() && (path.size() - 1) % stride != 0 && path_msg.x_m().size() < kMaxPathPoints) {
    path_msg.x_m().push_back(path.back().x());
    path_msg.y_m().push_back(path.back().y());
  }
  path_writer.write(path_msg);

  lockstep::Readiness ready("target", s.services);
  ready.reader(clock);
  ready.writer(state);
  ready.writer(ack.writer());
  ready.wait(s.run.ready_timeout_s);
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
      TargetSample t = target_at(c.time_s());
      t.tick = c.tick();
      t.time_s = c.time_s();
      msg::TargetState m = to_msg(t, id);
      state.write(m);
      if (lockstep) ack.send(c.tick());
    }
  }
  lockstep::finish(o.out_dir, "target", 2.0, state, path_writer, ack.writer());
}

}  // namespace uav::target
