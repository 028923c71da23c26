// uav_sensors: the eight proximity beams (report section 2.5) cast from the vehicle's state of each
// tick over the world the world role publishes: its map (world/octomap) and its walkers of the
// tick (world/walkers).
#include <iostream>
#include <memory>

#include "sensors/step.hpp"
#include "uav/convert.hpp"
#include "uav/service.hpp"
#include "uav/world_inbox.hpp"

namespace uav::sensors {
namespace {

const char* kAbout =
    "uav_sensors: casts the eight proximity beams N, S, E, W, NE, NW, SE, SW (fixed to the\n"
    "body) over the world role's map (world/octomap) and walkers (world/walkers). With the\n"
    "navigation sensors on (sensors.imu, position_rate_hz, altimeter_rate_hz): an IMU each\n"
    "step, a delayed position fix and an altimeter, seeded, each with its measurement time.\n";

class SensorsService final : public service::Service {
 public:
  explicit SensorsService(const ServiceOptions& o)
      : Service("sensors", o, service::Kind::kTicking) {}

 private:
  // The map comes before readiness (the world writes it in its on_open).
  void on_open() override {
    const Scenario& s = scenario();
    if (!wait_latched([this] { return world_.has(); }, "world/octomap", "world")) return;
    map_ = world_.take();
    // Per vehicle, each with its own noise (Scenario::sensors_of).
    for (std::size_t i = 0; i < vehicle_count(); ++i) steps_.emplace_back(s, *map_, i);
  }

  void step(const service::TickInfo& t) override {
    StepInputs in;
    in.vehicle = from_msg(*state_);
    for (std::size_t i = 0; i < vehicle_count(); ++i) {
      const msg::VehicleState* o = state_.of(i);
      if (i != t.vehicle && o != nullptr) in.others.push_back(from_msg(*o));
    }
    if (walkers_) in.walkers = from_msg(*walkers_).walkers;  // realtime: none yet at the start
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
  service::Input<msg::WalkerStates>& walkers_ = input<msg::WalkerStates>(
      service::Tick::kCurrent, service::Need::kRequired, "the walkers the beams meet");
  WorldInbox world_;
  service::Input<msg::OctomapMsg>& map_in_ = input<msg::OctomapMsg>(
      [this](const msg::OctomapMsg& m) { world_.put(m); }, "latched: the map, before tick 0");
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
