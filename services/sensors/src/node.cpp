#include "node.hpp"

#include <iostream>

#include "sensors/proximity.hpp"
#include "uav/convert.hpp"
#include "uav/dds.hpp"
#include "uav/lockstep.hpp"
#include "uav/world.hpp"

namespace uav::sensors {

const char* kHelp =
    "uav_sensors: rasterises the scenario's world into an OctoMap and casts the eight\n"
    "proximity beams N, S, E, W, NE, NW, SE, SW (fixed to the body) over it.\n"
    "  reads   vehicle/state (tick k), sim/clock (end of run)\n"
    "  writes  world/octomap (latched), sensors/proximity (tick k), sim/ack\n";

namespace {

constexpr std::size_t kMaxMapBytes = 4194304;  // the IDL bound of OctomapMsg::data

msg::Proximity to_proximity(const std::array<BeamReading, 8>& beams, const VehicleSample& v,
                            std::uint32_t id, double range_m) {
  msg::Proximity m;
  m.vehicle_id(id);
  m.tick(v.tick);
  m.time_s(v.time_s);
  m.range_max_m(range_m);
  for (std::size_t i = 0; i < beams.size(); ++i) {
    msg::Beam& b = m.beams()[i];
    b.hit(beams[i].hit);
    b.range_m(beams[i].range_m);
    b.origin_m(to_array(beams[i].origin_m));
    b.direction(to_array(beams[i].direction));
    b.hit_point_m(to_array(beams[i].hit_point_m));
  }
  return m;
}

}  // namespace

void run_node(const ServiceOptions& o) {
  const Scenario& s = o.scenario;
  const std::uint32_t id = s.run.vehicle_id;
  const bool lockstep = s.run.mode == TimeMode::kLockstep;
  const std::unique_ptr<octomap::OcTree> map = world::build_map(s.world);
  ProximitySensors sensors(*map, s.sensors);

  dds::Participant participant(o.domain, "sensors", o.qos_file);
  dds::Reader<msg::SimClock> clock(participant, "control");
  dds::Reader<msg::VehicleState> state(participant, "control");
  dds::Writer<msg::OctomapMsg> octomap_writer(participant, "latched");
  dds::Writer<msg::Proximity> proximity(participant, "control");
  lockstep::Acknowledger ack(participant, "sensors", id);

  msg::OctomapMsg map_msg;
  map_msg.vehicle_id(id);
  map_msg.tick(-1);
  map_msg.resolution_m(map->getResolution());
  map_msg.format("bt");
  std::vector<std::uint8_t> bytes = world::to_bytes(*map);
  if (bytes.size() > kMaxMapBytes) {
    throw std::runtime_error("the map of " + s.file + " takes " + std::to_string(bytes.size()) +
                             " bytes, more than world/octomap carries (" +
                             std::to_string(kMaxMapBytes) + "): use a coarser world.resolution");
  }
  map_msg.data(std::move(bytes));
  octomap_writer.write(map_msg);
  std::cerr << "uav_sensors: map of " << map->getNumLeafNodes() << " leaves at "
            << map->getResolution() << " m, " << map_msg.data().size() << " bytes\n";

  lockstep::Readiness ready("sensors", s.services);
  ready.reader(clock);
  ready.reader(state);
  ready.writer(proximity);
  ready.writer(ack.writer());
  ready.wait(s.run.ready_timeout_s);
  ack.send(-1);

  std::int64_t next = 0;
  bool done = false;
  while (!done && !dds::stop_requested()) {
    std::optional<msg::VehicleState> v;
    const auto have_input = [&] {
      if (lockstep::has_end_marker(clock.take_all())) done = true;
      if (done) return true;
      if (lockstep) {
        v = state.take_tick(next);
      } else if (auto all = state.take_all(); !all.empty()) {
        v = all.back();
      }
      return v.has_value();
    };
    if (!dds::wait_until(have_input, std::chrono::seconds(1)) || done) continue;
    const VehicleSample vehicle = from_msg(*v);
    msg::Proximity m = to_proximity(sensors.cast(vehicle), vehicle, id, s.sensors.range_m);
    proximity.write(m);
    if (lockstep) ack.send(next++);
  }
  lockstep::finish(o.out_dir, "sensors", 2.0, proximity, octomap_writer, ack.writer());
}

}  // namespace uav::sensors
