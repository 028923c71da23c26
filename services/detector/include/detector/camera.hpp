// A camera-like detector of the person (report 6.2: "replacing the ground-truth position data ...
// with an onboard computer vision module"): from the true vehicle pose and the true person it
// makes the frames a detector on the vehicle would give, and only those. Seeded; no clock: the
// same config, seed and sequence of calls give the same frames with any standard library
// (std::mt19937 and our own uniform / Gaussian / Poisson draws).
//
// Camera: at the vehicle's centre of mass, its optical axis the body x axis pitched down by
// camera_pitch_rad (about body y). The person is the point target_height_m above its ground
// position. A frame is due at each call whose tick is a multiple of run.rate_hz / rate_hz; it
// shows the world latency_s earlier (rounded to whole calls of the caller's step; the oldest
// kept pair while the run is younger), and carries that measurement time.
//
// The person is in a frame with probability p(r) = detection_probability + (r / range_m)
// (detection_probability_far - detection_probability) when all of these hold: its range r from
// the camera is at most range_m; its direction lies inside the field of view (|azimuth| <=
// fov_horizontal / 2, |elevation| <= fov_vertical / 2, both in the camera frame); and the line of
// sight is clear: no occupied voxel of the map (an OctoMap ray cast) and no walker cylinder
// (uav/walkers.hpp; the world's walkers of the measurement time) lies between camera and person. A
// detection is reported in the BODY frame (FLU) of the vehicle: azimuth about body z from body x
// (left positive), elevation up from the body x-y plane, range, each with Gaussian noise
// (bearing_sigma_rad on both angles, range_sigma_per_m * r on the range) and its sigmas. False
// detections: a Poisson number of mean false_detections per frame, each at a direction uniform in
// the field of view and a range uniform in (0, range_m], flagged false only in the frame's truth
// fields (which a node never publishes; they are for tests and metrics).
//
// Draws per frame, in this order whatever is seen: the detection draw, three noise draws, the
// false-detection count, then four draws per false detection.
#pragma once

#include <octomap/OcTree.h>

#include <cstdint>
#include <deque>
#include <optional>
#include <random>
#include <vector>

#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"
#include "uav/walkers.hpp"

namespace uav::detector {

struct Detection {
  double azimuth_rad = 0.0;    // body frame, about body z from body x
  double elevation_rad = 0.0;  // body frame, up from the body x-y plane
  double range_m = 0.0;        // from the vehicle's centre
  double sigma_bearing_rad = 0.0;
  double sigma_range_m = 0.0;
  bool false_alarm = false;  // truth, never published
};

struct Frame {
  std::int64_t tick = 0;  // the call that delivers it
  double time_s = 0.0;
  double measurement_time_s = 0.0;  // of the world it shows
  std::vector<Detection> detections;
  // Truth, for tests and metrics (never published): whether the person was in range, in the
  // field of view and unoccluded at the measurement time, and if not, why.
  bool visible = false;
  bool occluded = false;
};

class Camera {
 public:
  // `map` may be null (no static obstacles); it must outlive the camera. step_s: the caller's
  // step (its period); run_rate_hz: run.rate_hz. Throws std::invalid_argument for a rate that
  // does not divide the run's, a field of view outside (0, pi), a probability outside [0, 1], a
  // negative noise or latency.
  Camera(const DetectorConfig& config, const octomap::OcTree* map, double run_rate_hz,
         double step_s);

  // One call per step with the truth of its tick (vehicle.tick and time_s set; the target and
  // the walkers of the same tick). A frame when one is due; it sees the walkers kept with the
  // vehicle of its measurement time.
  std::optional<Frame> step(const VehicleSample& vehicle, const TargetSample& target,
                            const std::vector<WalkerSample>& walkers = {});

 private:
  DetectorConfig config_;
  struct Seen {
    VehicleSample vehicle;
    TargetSample target;
    std::vector<WalkerSample> walkers;
  };
  const octomap::OcTree* map_;
  std::int64_t period_ticks_ = 1;
  std::size_t latency_steps_ = 0;
  std::deque<Seen> history_;  // the newest last
  std::mt19937 generator_;
};

}  // namespace uav::detector
