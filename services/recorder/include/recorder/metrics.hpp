// The metrics of a run (docs/ARCHITECTURE.md, "metrics.json"), from ground truth: vehicle/state
// and target/state of the same tick, control/debug for the tilt saturation. Plain inputs, no DDS.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "uav/types.hpp"

namespace uav::recorder {

struct TickRecord {
  std::int64_t tick = 0;
  double time_s = 0.0;
  std::optional<VehicleSample> vehicle;
  std::optional<TargetSample> target;
  std::optional<bool> tilt_saturated;  // from control/debug
  std::optional<double> clearance_m;   // surface to nearest occupied voxel (obstacle worlds)
};

struct MetricsConfig {
  std::string scenario;
  std::uint32_t seed = 0;
  double follow_distance_m = 1.2;
  double height_m = 1.5;
  double settle_s = 5.0;
  bool world_has_obstacles = false;
};

struct Metrics {
  double follow_distance_m = 0.0;
  double distance_mean_m = 0.0;
  double distance_rms_error_m = 0.0;
  double distance_peak_m = 0.0;
  std::optional<double> min_clearance_m;  // null in an empty world
  int collisions = 0;                     // contacts: clearance falling below zero
  double tilt_saturation_fraction = 0.0;  // ticks with roll or pitch command at its limit
  double max_tilt_rad = 0.0;              // largest angle between body z and world z
  double altitude_max_error_m = 0.0;      // |z - (target z + height)|, after settle
  double sim_time_s = 0.0;
  double wall_time_s = 0.0;
  std::int64_t steps = 0;
  double real_time_factor = 0.0;
  std::string scenario;
  std::uint32_t seed = 0;
  std::int64_t evaluated_ticks = 0;  // ticks after settle with vehicle and target
  std::map<std::string, std::uint64_t> samples_received;  // per topic
  // Per topic, as the writers counted them (services that exited cleanly report theirs).
  std::map<std::string, std::uint64_t> samples_written;
  // Per service: wall microseconds per stepped tick in its step and waiting for its inputs
  // (from the done hellos; the cost of each part of the run, for tools/bench).
  struct ServiceTime {
    double step_us_per_tick = 0.0;
    double wait_us_per_tick = 0.0;
  };
  std::map<std::string, ServiceTime> service_time;
};

// Horizontal distance vehicle-target: the report's 2D distance (section 5.1).
double horizontal_distance(const VehicleSample& v, const TargetSample& t);

Metrics compute_metrics(const std::map<std::int64_t, TickRecord>& ticks, const MetricsConfig& c,
                        std::int64_t steps, double sim_time_s, double wall_time_s);

std::string to_json(const Metrics& m);

}  // namespace uav::recorder
