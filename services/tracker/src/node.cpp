// uav_tracker: the constant-velocity Kalman filter of the person (tracker/tracker.hpp) over the
// detector's frames, placed with the vehicle's pose of their measurement time (the estimate when
// the run has an estimator, else the truth); target/estimate each tick, which the controller
// follows when the run has a tracker.
#include <vector>

#include "tracker/step.hpp"
#include "uav/convert.hpp"
#include "uav/service.hpp"

namespace uav::tracker {
namespace {

const char* kAbout =
    "uav_tracker: a constant-velocity Kalman filter turning the detector's frames into the\n"
    "person's track (position, velocity, covariance) with a lost flag, on target/estimate.\n"
    "Detections are gated; a lost track restarts on a detection near its prediction.\n";

class TrackerService final : public service::Service {
 public:
  explicit TrackerService(const ServiceOptions& o)
      : Service("tracker", o, service::Kind::kTicking) {}

 private:
  void step(const service::TickInfo& t) override {
    StepInputs in;
    in.vehicle = vehicle_.sample();
    if (frames_) in.frames = from_msg(*frames_);
    msg::TargetTrack m = to_msg(steps_[t.vehicle].step(in, t), vehicle_id());
    track_.write(m);
  }

  const service::VehicleInput vehicle_ = vehicle_input();
  service::Input<msg::TargetDetections>& frames_ = input<msg::TargetDetections>(
      service::Tick::kCurrent, service::Need::kRequired, "the detector's frames");
  service::Output<msg::TargetTrack>& track_ = answer<msg::TargetTrack>("each tick: its answer");
  std::vector<Step> steps_ =
      per_vehicle<Step>([this](std::size_t i) { return Step(scenario(), i); });
};

}  // namespace
}  // namespace uav::tracker

namespace uav::tracker {
service::Factory factory() { return service::factory_of<TrackerService>("uav_tracker", kAbout); }
}  // namespace uav::tracker
