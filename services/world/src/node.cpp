// uav_world: the world role. The static world (the scenario's obstacles, rasterised into an
// OctoMap) latched on world/octomap before readiness, and the walkers of each tick on
// world/walkers, its answer to the tick (world/step.hpp). uav_world_shadow is the same role with
// another walker mover (world::ShadowMover), to show that every consumer sees this role's walkers.
#include <iostream>
#include <memory>
#include <stdexcept>
#include <string>

#include "uav/convert.hpp"
#include "uav/service.hpp"
#include "uav/world.hpp"
#include "world/step.hpp"

namespace uav::world {
namespace {

const char* kAbout =
    "uav_world: the world of the run. Rasterises the scenario's obstacles (world.obstacles,\n"
    "world.map_file) into an OctoMap, published once, latched, on world/octomap, and moves\n"
    "the scenario's walkers (world.walkers): their cylinders at each tick on world/walkers,\n"
    "its answer to the tick (an empty list in a world without walkers). The sensors, the\n"
    "detector, the dynamics and the recorder take the world from these two topics.\n";

const char* kShadowAbout =
    "uav_world_shadow: the world role with another walker mover, for the swap test: the\n"
    "scenario's obstacles and walkers and, from half the run on, one walker more standing\n"
    "wherever the first vehicle is (a cylinder of 0.6 m reaching 1 m above its centre): the\n"
    "beams, the detector and the dynamics' crash check must see it.\n";

constexpr std::size_t kMaxMapBytes = 4194304;  // the IDL bound of OctomapMsg::data

class WorldService : public service::Service {
 public:
  WorldService(const ServiceOptions& o, bool shadow)
      : Service("world", o, service::Kind::kTicking),
        step_(make_mover(scenario(), shadow)),
        vehicles_(shadow
                      ? &input<msg::VehicleState>(service::Tick::kCurrent, service::Need::kRequired,
                                                  "where the shadow walker stands")
                      : nullptr) {}

 private:
  static std::unique_ptr<Mover> make_mover(const Scenario& s, bool shadow) {
    if (shadow) return std::make_unique<ShadowMover>(s.world, shadow_start_s(s));
    return std::make_unique<ScenarioMover>(s.world);
  }

  // The map goes out before readiness: the planner plans in it while the others get ready.
  void on_open() override {
    const Scenario& s = scenario();
    const std::unique_ptr<octomap::OcTree> map = world::map(s);
    msg::OctomapMsg m;
    m.vehicle_id(run_vehicle_id());
    m.tick(-1);
    m.resolution_m(map->getResolution());
    m.format("bt");
    std::vector<std::uint8_t> bytes = to_bytes(*map);
    if (bytes.size() > kMaxMapBytes) {
      throw std::runtime_error("the map of " + s.file + " takes " + std::to_string(bytes.size()) +
                               " bytes, more than world/octomap carries (" +
                               std::to_string(kMaxMapBytes) + "): use a coarser world.resolution");
    }
    m.data(std::move(bytes));
    map_out_.write(m);
    std::cerr << "uav_world: map of " << map->getNumLeafNodes() << " leaves at "
              << map->getResolution() << " m, " << m.data().size() << " bytes\n";
  }

  // The walkers are the run's, not a vehicle's: written once a tick, with the first vehicle.
  void step(const service::TickInfo& t) override {
    if (t.vehicle != 0) return;
    StepInputs in;
    if (vehicles_ != nullptr) {
      for (std::size_t i = 0; i < vehicle_count(); ++i) {
        if (const msg::VehicleState* v = vehicles_->of(i)) in.vehicles.push_back(from_msg(*v));
      }
    }
    msg::WalkerStates w = to_msg(step_.step(in, t).walkers, run_vehicle_id());
    walkers_out_.write(w);  // its answer
  }

  Step step_;
  service::Input<msg::SimClock>& clock_ =
      input<msg::SimClock>(service::Tick::kCurrent, service::Need::kRequired, "each tick");
  service::Input<msg::VehicleState>* vehicles_;
  service::Output<msg::OctomapMsg>& map_out_ = output<msg::OctomapMsg>("latched, once");
  service::Output<msg::WalkerStates>& walkers_out_ =
      answer<msg::WalkerStates>("each tick: its answer (empty without walkers)");
};

class ScenarioWorld final : public WorldService {
 public:
  explicit ScenarioWorld(const ServiceOptions& o) : WorldService(o, false) {}
};
class ShadowWorld final : public WorldService {
 public:
  explicit ShadowWorld(const ServiceOptions& o) : WorldService(o, true) {}
};

}  // namespace

service::Factory factory() { return service::factory_of<ScenarioWorld>("uav_world", kAbout); }
service::Factory shadow_factory() {
  return service::factory_of<ShadowWorld>("uav_world_shadow", kShadowAbout);
}

}  // namespace uav::world
