// uav_sensors: the scenario's world rasterised into an OctoMap, and the eight proximity beams
// (report section 2.5) cast over it from the vehicle's state of each tick.
#include <iostream>
#include <memory>

#include "sensors/step.hpp"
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
    for (std::size_t i = 0; i < vehicle_count(); ++i) steps_.emplace_back(s, *map_, i);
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
    StepInputs in;
    in.vehicle = from_msg(*state_);
    for (std::size_t i = 0; i < vehicle_count(); ++i) {
      const msg::VehicleState* o = state_.of(i);
      if (i != t.vehicle && o != nullptr) in.others.push_back(from_msg(*o));
    }
    const StepOutputs out = steps_[t.vehicle].step(in, t);
    const std::uint32_t id = vehicle_id();
    if (out.imu) {
      msg::ImuSample m = to_msg(*out.imu, id);
      imu_.write(m);
    }
    if (out.fix) {
      msg::PositionFix m = to_msg(*out.fix, id);
      fix_.write(m);
    }
    if (out.altimeter) {
      msg::AltimeterSample m = to_msg(*out.altimeter, id);
      altimeter_.write(m);
    }
    msg::Proximity m = to_msg(out.proximity, id);
    beams_.write(m);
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
  std::vector<Step> steps_;  // per vehicle
};

}  // namespace
}  // namespace uav::sensors

namespace uav::sensors {
service::Factory factory() { return service::factory_of<SensorsService>("uav_sensors", kAbout); }
}  // namespace uav::sensors
