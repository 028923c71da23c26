// uav_sensors: the scenario's world rasterised into an OctoMap, and the eight proximity beams
// (report section 2.5) cast over it from the vehicle's state of each tick.
#include <iostream>
#include <memory>
#include <optional>

#include "sensors/proximity.hpp"
#include "uav/convert.hpp"
#include "uav/service.hpp"
#include "uav/world.hpp"

namespace uav::sensors {
namespace {

const char* kAbout =
    "uav_sensors: rasterises the scenario's world into an OctoMap and casts the eight\n"
    "proximity beams N, S, E, W, NE, NW, SE, SW (fixed to the body) over it.\n";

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

class SensorsService final : public service::Service {
 public:
  explicit SensorsService(const ServiceOptions& o)
      : Service("sensors", o, service::Kind::kTicking) {}

 private:
  // The map goes out before readiness: the planner plans in it while the others get ready.
  void on_open() override {
    const Scenario& s = scenario();
    map_ = world::build_map(s.world);
    sensors_.emplace(*map_, s.sensors);
    msg::OctomapMsg m;
    m.vehicle_id(vehicle_id());
    m.tick(-1);
    m.resolution_m(map_->getResolution());
    m.format("bt");
    std::vector<std::uint8_t> bytes = world::to_bytes(*map_);
    if (bytes.size() > kMaxMapBytes) {
      throw std::runtime_error("the map of " + s.file + " takes " + std::to_string(bytes.size()) +
                               " bytes, more than world/octomap carries (" +
                               std::to_string(kMaxMapBytes) + "): use a coarser world.resolution");
    }
    m.data(std::move(bytes));
    map_out_.write(m);
    std::cerr << "uav_sensors: map of " << map_->getNumLeafNodes() << " leaves at "
              << map_->getResolution() << " m, " << m.data().size() << " bytes\n";
  }

  void step(const service::TickInfo&) override {
    const VehicleSample vehicle = from_msg(*state_);
    msg::Proximity m =
        to_proximity(sensors_->cast(vehicle), vehicle, vehicle_id(), scenario().sensors.range_m);
    beams_.write(m);
  }

  service::Input<msg::VehicleState>& state_ =
      input<msg::VehicleState>(service::Tick::kCurrent, service::Need::kRequired, "beam origins");
  service::Output<msg::OctomapMsg>& map_out_ = output<msg::OctomapMsg>("latched, once");
  service::Output<msg::Proximity>& beams_ = answer<msg::Proximity>("each tick: its answer");
  std::unique_ptr<octomap::OcTree> map_;
  std::optional<ProximitySensors> sensors_;
};

}  // namespace
}  // namespace uav::sensors

namespace uav::sensors {
service::Factory factory() { return service::factory_of<SensorsService>("uav_sensors", kAbout); }
}  // namespace uav::sensors
