// uav_detector: the camera-like detector of the person (detector/camera.hpp). From the true
// vehicle pose and the true person it makes the frames a camera on the vehicle would give, at
// detector.rate_hz, and publishes only those: bearings and ranges, never the truth.
#include <memory>
#include <optional>

#include "detector/camera.hpp"
#include "uav/convert.hpp"
#include "uav/service.hpp"
#include "uav/world.hpp"

namespace uav::detector {
namespace {

const char* kAbout =
    "uav_detector: a camera on the vehicle that sees the person (report 6.2): field of view,\n"
    "range, rate and latency, bearing and range noise, a detection probability falling with\n"
    "range, false detections, and occlusion by the map (an OctoMap ray cast) and by walkers.\n"
    "It publishes its frames on sensors/detections, body frame, never the truth.\n";

constexpr std::size_t kMaxDetections = 16;  // the IDL bound of TargetDetections

class DetectorService final : public service::Service {
 public:
  explicit DetectorService(const ServiceOptions& o)
      : Service("detector", o, service::Kind::kTicking) {}

 private:
  void on_open() override {
    const Scenario& s = scenario();
    if (!s.world.empty()) map_ = world::build_map(s.world);
    // A camera per vehicle, each with its own draws (Scenario::detector_of).
    for (std::size_t i = 0; i < vehicle_count(); ++i) {
      cameras_.emplace_back(s.detector_of(i), map_.get(), walker_paths(s.world), s.run.rate_hz,
                            s.run.dt() * period_ticks());
    }
  }

  void step(const service::TickInfo& tick) override {
    VehicleSample v = from_msg(*state_);
    TargetSample t = from_msg(*target_);
    const std::optional<Frame> f = cameras_[tick.vehicle].step(v, t);
    // Every step of the detector's rate is a frame (a frame may see nothing).
    msg::TargetDetections m;
    m.vehicle_id(vehicle_id());
    m.tick(v.tick);
    m.time_s(v.time_s);
    m.measurement_time_s(f ? f->measurement_time_s : v.time_s);
    if (f) {
      for (const Detection& d : f->detections) {
        if (m.detections().size() >= kMaxDetections) break;
        msg::Detection out;
        out.azimuth_rad(d.azimuth_rad);
        out.elevation_rad(d.elevation_rad);
        out.range_m(d.range_m);
        out.sigma_bearing_rad(d.sigma_bearing_rad);
        out.sigma_range_m(d.sigma_range_m);
        m.detections().push_back(out);
      }
    }
    frames_.write(m);
  }

  service::Input<msg::VehicleState>& state_ = input<msg::VehicleState>(
      service::Tick::kCurrent, service::Need::kRequired, "the camera's pose (the truth)");
  service::Input<msg::TargetState>& target_ = input<msg::TargetState>(
      service::Tick::kCurrent, service::Need::kRequired, "the person it may see (the truth)");
  service::Output<msg::TargetDetections>& frames_ =
      answer<msg::TargetDetections>("each frame: its answer");
  std::unique_ptr<octomap::OcTree> map_;
  std::vector<Camera> cameras_;  // per vehicle
};

}  // namespace
}  // namespace uav::detector

namespace uav::detector {
service::Factory factory() { return service::factory_of<DetectorService>("uav_detector", kAbout); }
}  // namespace uav::detector
