// uav_tracker: the constant-velocity Kalman filter of the person (tracker/tracker.hpp) over the
// detector's frames, placed with the vehicle's pose of their measurement time (the estimate when
// the run has an estimator, else the truth); target/estimate each tick, which the controller
// follows when the run has a tracker.
#include <cmath>
#include <optional>

#include "tracker/tracker.hpp"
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
    const VehicleSample v = vehicle_.sample();
    Person& person = people_[t.vehicle];
    Tracker& tracker_ = person.tracker;
    tracker_.add_pose(v);
    if (frames_ && frames_->tick() != person.last_frame) {
      person.last_frame = frames_->tick();
      std::vector<DetectionIn> in;
      for (const msg::Detection& d : frames_->detections()) {
        DetectionIn x;
        x.azimuth_rad = d.azimuth_rad();
        x.elevation_rad = d.elevation_rad();
        x.range_m = d.range_m();
        x.sigma_bearing_rad = d.sigma_bearing_rad();
        x.sigma_range_m = d.sigma_range_m();
        in.push_back(x);
      }
      tracker_.update(frames_->measurement_time_s(), in);
    }
    const Track k = tracker_.estimate(v.time_s);
    // The heading of the walk, held while the person (nearly) stands.
    if (k.velocity_mps.norm() > 0.2) {
      person.yaw_rad = std::atan2(k.velocity_mps.y(), k.velocity_mps.x());
    }
    msg::TargetTrack m;
    m.vehicle_id(vehicle_id());
    m.tick(t.tick);
    m.time_s(v.time_s);
    m.initialised(k.initialised);
    m.lost(k.lost);
    m.last_detection_s(k.last_detection_s);
    m.position_m({k.position_m.x(), k.position_m.y(), 0.0});
    m.velocity_mps({k.velocity_mps.x(), k.velocity_mps.y(), 0.0});
    m.yaw_rad(person.yaw_rad);
    for (int i = 0; i < 4; ++i) {
      for (int j = 0; j < 4; ++j) m.covariance()[4 * i + j] = k.covariance(i, j);
    }
    m.accepted(static_cast<std::uint32_t>(k.accepted));
    m.rejected(static_cast<std::uint32_t>(k.rejected));
    track_.write(m);
  }

  const service::VehicleInput vehicle_ = vehicle_input();
  service::Input<msg::TargetDetections>& frames_ = input<msg::TargetDetections>(
      service::Tick::kCurrent, service::Need::kRequired, "the detector's frames");
  service::Output<msg::TargetTrack>& track_ = answer<msg::TargetTrack>("each tick: its answer");
  // Per vehicle, the track of the person it follows.
  struct Person {
    Tracker tracker;
    std::int64_t last_frame = -1;
    double yaw_rad = 0.0;
  };
  std::vector<Person> people_ = per_vehicle<Person>([this](std::size_t i) {
    return Person{Tracker(scenario().tracker), -1, scenario().target_of(i).heading_rad};
  });
};

}  // namespace
}  // namespace uav::tracker

namespace uav::tracker {
service::Factory factory() { return service::factory_of<TrackerService>("uav_tracker", kAbout); }
}  // namespace uav::tracker
