// uav_detector: the camera-like detector of the person (detector/camera.hpp). From the true
// vehicle pose and the true person it makes the frames a camera on the vehicle would give, at
// detector.rate_hz, and publishes only those: bearings and ranges, never the truth.
#include <memory>
#include <vector>

#include "detector/step.hpp"
#include "uav/convert.hpp"
#include "uav/service.hpp"
#include "uav/world_inbox.hpp"

namespace uav::detector {
namespace {

const char* kAbout =
    "uav_detector: a camera on the vehicle that sees the person (report 6.2): field of view,\n"
    "range, rate and latency, bearing and range noise, a detection probability falling with\n"
    "range, false detections, and occlusion by the map (an OctoMap ray cast) and by walkers.\n"
    "It publishes its frames on sensors/detections, body frame, never the truth.\n";

class DetectorService final : public service::Service {
 public:
  explicit DetectorService(const ServiceOptions& o)
      : Service("detector", o, service::Kind::kTicking) {}

 private:
  void on_open() override {
    const Scenario& s = scenario();
    // The world role's map (before readiness); a run without one sees through empty space.
    if (s.services.has("world")) {
      if (!wait_latched([this] { return world_.has(); }, "world/octomap", "world")) return;
      map_ = world_.take();
    }
    // A camera per vehicle, each with its own draws (Scenario::detector_of).
    for (std::size_t i = 0; i < vehicle_count(); ++i) steps_.emplace_back(s, map_.get(), i);
  }

  void step(const service::TickInfo& t) override {
    StepInputs in;
    in.vehicle = from_msg(*state_);
    in.target = from_msg(*target_);
    if (walkers_ != nullptr && *walkers_) in.walkers = from_msg(**walkers_).walkers;
    msg::TargetDetections m = to_msg(steps_[t.vehicle].step(in, t), vehicle_id());
    frames_.write(m);
  }

  service::Input<msg::VehicleState>& state_ = input<msg::VehicleState>(
      service::Tick::kCurrent, service::Need::kRequired, "the camera's pose (the truth)");
  service::Input<msg::TargetState>& target_ = input<msg::TargetState>(
      service::Tick::kCurrent, service::Need::kRequired, "the person it may see (the truth)");
  // A run without a world role has neither (an empty world: nothing occludes).
  service::Input<msg::WalkerStates>* walkers_ =
      input_if<msg::WalkerStates>(scenario().services.has("world"), service::Tick::kCurrent,
                                  service::Need::kRequired, "the walkers that may hide the person");
  WorldInbox world_;
  service::Input<msg::OctomapMsg>& map_in_ = input<msg::OctomapMsg>(
      [this](const msg::OctomapMsg& m) { world_.put(m); }, "latched: the map, before tick 0");
  service::Output<msg::TargetDetections>& frames_ =
      answer<msg::TargetDetections>("each frame: its answer");
  std::unique_ptr<octomap::OcTree> map_;
  std::vector<Step> steps_;  // per vehicle
};

}  // namespace
}  // namespace uav::detector

namespace uav::detector {
service::Factory factory() { return service::factory_of<DetectorService>("uav_detector", kAbout); }
}  // namespace uav::detector
