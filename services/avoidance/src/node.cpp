#include "node.hpp"

#include "avoidance/vortex_field.hpp"
#include "uav/convert.hpp"
#include "uav/dds.hpp"
#include "uav/lockstep.hpp"

namespace uav::avoidance {

const char* kHelp =
    "uav_avoidance: repulsive + vortex potential field over the beams' hits, with smoothing,\n"
    "saturation, damping, blending and hysteresis (each switchable in the scenario).\n"
    "  reads   vehicle/state (tick k), target/state, sensors/proximity (tick k-1), sim/clock\n"
    "  writes  avoidance/command (tick k), sim/ack\n";

void run_node(const ServiceOptions& o) {
  const Scenario& s = o.scenario;
  const std::uint32_t id = s.run.vehicle_id;
  const bool lockstep = s.run.mode == TimeMode::kLockstep;
  const bool has_target = s.services.has("target");
  const bool has_sensors = s.services.has("sensors");
  VortexField field(s.avoidance, s.controller);

  dds::Participant participant(o.domain, "avoidance", o.qos_file);
  dds::Reader<msg::SimClock> clock(participant, "control");
  dds::Reader<msg::VehicleState> state(participant, "control");
  dds::Reader<msg::TargetState> target(participant, "control");
  dds::Reader<msg::Proximity> proximity(participant, "control");
  dds::Writer<msg::AvoidanceCommand> command(participant, "control");
  lockstep::Acknowledger ack(participant, "avoidance", id);

  lockstep::Readiness ready("avoidance", s.services);
  ready.reader(clock);
  ready.reader(state);
  ready.reader(target);
  ready.reader(proximity);
  ready.writer(command);
  ready.writer(ack.writer());
  ready.wait(s.run.ready_timeout_s);
  ack.send(-1);

  std::int64_t next = 0;
  std::optional<msg::TargetState> last_target;
  std::optional<msg::Proximity> last_proximity;
  bool done = false;
  while (!done && !dds::stop_requested()) {
    std::optional<msg::VehicleState> v;
    const auto inputs_ready = [&] {
      if (lockstep::has_end_marker(clock.take_all())) done = true;
      if (done) return true;
      if (lockstep) {
        if (!v) v = state.take_tick(next);
        if (!v) return false;
        if (next > 0 && has_target && !lockstep::take_input(target, last_target, next - 1))
          return false;
        if (next > 0 && has_sensors && !lockstep::take_input(proximity, last_proximity, next - 1))
          return false;
        return true;
      }
      auto all = state.take_all();
      if (all.empty()) return false;
      v = all.back();
      if (auto t = target.latest()) last_target = t;
      if (auto p = proximity.latest()) last_proximity = p;
      return true;
    };
    if (!dds::wait_until(inputs_ready, std::chrono::seconds(1)) || done) continue;

    Input in;
    in.vehicle = from_msg(*v);
    in.has_target = last_target.has_value();
    if (in.has_target) in.target = from_msg(*last_target);
    if (last_proximity) {
      for (const auto& b : last_proximity->beams()) {
        if (b.hit()) in.hits_m.emplace_back(b.hit_point_m()[0], b.hit_point_m()[1]);
      }
    }
    AvoidanceSample out = field.step(in, s.run.dt());
    out.tick = in.vehicle.tick;
    out.time_s = in.vehicle.time_s;
    // Beams older than the sensing timeout (sensors dead or hung) make the command blind: the
    // controller then holds position instead of flying on into what it cannot see.
    out.sensing_ok =
        !has_sensors || (last_proximity && in.vehicle.time_s - last_proximity->time_s() <=
                                               s.controller.sensing_timeout_s);
    msg::AvoidanceCommand m = to_msg(out, id);
    command.write(m);
    if (lockstep) ack.send(next++);
  }
  lockstep::finish(o.out_dir, "avoidance", 2.0, command, ack.writer());
}

}  // namespace uav::avoidance
