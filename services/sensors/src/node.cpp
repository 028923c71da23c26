// uav_sensors: the scenario's world rasterised into an OctoMap, and the eight proximity beams
// (report section 2.5) cast over it from the vehicle's state of each tick.
#include <iostream>
#include <memory>
#include <optional>

#include "sensors/navigation.hpp"
#include "sensors/proximity.hpp"
#include "uav/convert.hpp"
#include "uav/service.hpp"
#include "uav/world.hpp"

namespace uav::sensors {
namespace {

const char* kAbout =
    "uav_sensors: rasterises the scenario's world into an OctoMap and casts the eight\n"
    "proximity beams N, S, E, W, NE, NW, SE, SW (fixed to the body) over it. With the\n"
    "navigation sensors on (sensors.imu, position_rate_hz, altimeter_rate_hz): an IMU each\n"
    "step, a delayed position fix and an altimeter, seeded, each with its measurement time.\n";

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
    b.status(static_cast<std::uint8_t>(beams[i].status));
    b.range_m(beams[i].range_m);
    b.origin_m(to_array(beams[i].origin_m));
    b.direction(to_array(beams[i].direction));
    b.hit_point_m(to_array(beams[i].hit_point_m));
    b.hit_velocity_mps(to_array(beams[i].hit_velocity_mps));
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
    // Per vehicle, each with its own noise (Scenario::sensors_of).
    for (std::size_t i = 0; i < vehicle_count(); ++i) {
      const SensorsConfig c = s.sensors_of(i);
      sensors_.emplace_back(*map_, c, walker_paths(s.world));
      if (s.sensors.navigation()) {
        navigation_.emplace_back(c, s.run.rate_hz, s.run.dt() * period_ticks());
      }
    }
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

  void step(const service::TickInfo& t) override {
    const VehicleSample vehicle = from_msg(*state_);
    if (!navigation_.empty()) publish(navigation_[t.vehicle].step(vehicle));
    // The other vehicles of the tick: obstacles the beams meet.
    std::vector<MovingSphere> others;
    for (std::size_t i = 0; i < vehicle_count(); ++i) {
      const msg::VehicleState* o = state_.of(i);
      if (i == t.vehicle || o == nullptr) continue;
      others.push_back(sphere_of(from_msg(*o), scenario().vehicle.radius_m));
    }
    msg::Proximity m = to_proximity(sensors_[t.vehicle].cast(vehicle, others), vehicle,
                                    vehicle_id(), scenario().sensors.range_m);
    beams_.write(m);
  }

  void publish(const NavigationReadings& r) {
    const std::uint32_t id = vehicle_id();
    if (r.imu) {
      msg::ImuSample m;
      m.vehicle_id(id);
      m.tick(r.imu->tick);
      m.time_s(r.imu->time_s);
      m.dt_s(r.imu->dt_s);
      m.accel_mps2(to_array(r.imu->accel_mps2));
      m.gyro_radps(to_array(r.imu->gyro_radps));
      imu_.write(m);
    }
    if (r.fix) {
      msg::PositionFix m;
      m.vehicle_id(id);
      m.tick(r.fix->tick);
      m.time_s(r.fix->time_s);
      m.measurement_time_s(r.fix->measurement_time_s);
      m.position_m(to_array(r.fix->position_m));
      m.sigma_m(to_array(r.fix->sigma_m));
      fix_.write(m);
    }
    if (r.altimeter) {
      msg::AltimeterSample m;
      m.vehicle_id(id);
      m.tick(r.altimeter->tick);
      m.time_s(r.altimeter->time_s);
      m.measurement_time_s(r.altimeter->measurement_time_s);
      m.height_m(r.altimeter->height_m);
      m.sigma_m(r.altimeter->sigma_m);
      altimeter_.write(m);
    }
  }

  service::Input<msg::VehicleState>& state_ =
      input<msg::VehicleState>(service::Tick::kCurrent, service::Need::kRequired, "beam origins");
  service::Output<msg::OctomapMsg>& map_out_ = output<msg::OctomapMsg>("latched, once");
  service::Output<msg::ImuSample>& imu_ = output<msg::ImuSample>("each step (sensors.imu)");
  service::Output<msg::PositionFix>& fix_ = output<msg::PositionFix>("at sensors.position_rate_hz");
  service::Output<msg::AltimeterSample>& altimeter_ =
      output<msg::AltimeterSample>("at sensors.altimeter_rate_hz");
  service::Output<msg::Proximity>& beams_ = answer<msg::Proximity>("each tick: its answer");
  std::unique_ptr<octomap::OcTree> map_;
  std::vector<ProximitySensors> sensors_;      // per vehicle
  std::vector<NavigationSensors> navigation_;  // per vehicle (none without navigation sensors)
};

}  // namespace
}  // namespace uav::sensors

namespace uav::sensors {
service::Factory factory() { return service::factory_of<SensorsService>("uav_sensors", kAbout); }
}  // namespace uav::sensors
