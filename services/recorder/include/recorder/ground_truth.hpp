// The ground truth of a run from its samples, as they come: each tick's record assembled from the
// metrics topics, handed on once complete, measured against the world's map and its walkers
// (vehicle_clearance.csv), and summed into metrics.json's figures (RunMetrics). No DDS: the
// recorder feeds it the samples as they arrive, and uav_metrics the samples run.mcap holds in the
// order the recorder took them, so a run whose recorder died still gets its metrics.json, and a
// whole run's come out the same either way.
#pragma once

#include <uav_msgs/uav_msgs.h>

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "recorder/csv_file.hpp"
#include "recorder/metrics.hpp"
#include "uav/scenario.hpp"

namespace uav::world {
class Clearance;
}

namespace uav::recorder {

// The metrics' settings of vehicle i, from the scenario: its follow point (the controller section
// with its formation offset; its distance from the person counts the lateral offset) and its
// person.
MetricsConfig metrics_config(const Scenario& s, std::size_t i);

// In realtime a tick is complete once the vehicle/state of the tick this many later came.
constexpr std::int64_t kTickWindow = 200;

class GroundTruth {
 public:
  // The topics some service of the run writes (the recorder: from the hellos; uav_metrics: the
  // channels of run.mcap). Asked when a tick could be handed on, at most every kWrittenRefresh
  // vehicle states: in lockstep a tick is complete once every metrics topic written came past it.
  using Written = std::function<std::vector<std::string>()>;
  // `dir`: where vehicle_clearance.csv and world_footprint.csv go; `program` names the warnings.
  GroundTruth(const Scenario& s, std::string dir, Written written, std::string program);
  ~GroundTruth();

  // vehicle_clearance.csv opened (once the map came); the first write error throws.
  void take(const msg::SimClock& m);
  void take(const msg::VehicleState& m);
  void take(const msg::SimEvent& m);
  void take(const msg::SimEnd& m);
  void take(const msg::OctomapMsg& m);
  void take(const msg::WalkerStates& m);
  void take(const msg::TargetState& m);
  void take(const msg::ControlDebug& m);
  void take(const msg::VehicleEstimate& m);
  void take(const msg::TargetTrack& m);

  // The index of a vehicle_id among the run's vehicles.
  std::optional<std::size_t> index_of(std::uint32_t vehicle_id) const {
    return metrics_.index_of(vehicle_id);
  }
  std::size_t vehicles() const { return metrics_.size(); }
  // The ticks reached: the end marker's (none before it came) and the newest sim/clock time.
  std::optional<std::int64_t> end_tick() const { return end_tick_; }
  double last_time_s() const { return last_time_s_; }

  // vehicle_clearance.csv to the operating system, whole rows.
  void flush();
  // Best effort after a write failure: what the disk takes, no throw.
  void flush_quietly() noexcept;
  // The end: every tick still held handed on (warnings for late samples and unknown vehicles),
  // vehicle_clearance.csv closed, world_footprint.csv written (a run with a map), and the
  // figures; the caller adds what it knows of the run's samples and timing.
  Metrics finish(double wall_time_s);

  static constexpr std::array<std::string_view, 6> kMetricTopics = {
      "vehicle/state",    "target/state",    "control/debug",
      "vehicle/estimate", "target/estimate", "world/walkers"};

 private:
  bool map_expected();
  void heard(std::size_t topic, std::int64_t tick);
  void note_writers();
  void release_ticks();
  void complete(std::size_t vehicle, TickRecord& r);
  void write_footprint();
  std::string vehicle_ids() const;

  const Scenario& s_;
  std::string dir_;
  Written written_;
  std::string program_;
  std::vector<std::uint8_t> map_bytes_;
  // Per vehicle and tick, only the ticks not yet complete (about kTickWindow per vehicle); the
  // ground truth of those handed on goes to the accumulators and vehicle_clearance.csv.
  RunMetrics metrics_;
  static constexpr std::size_t kStateTopic = 0;
  static constexpr std::size_t kWalkersTopic = 5;
  static constexpr int kWrittenRefresh = 1000;
  TickFrontier frontier_{kMetricTopics.size()};
  std::optional<std::int64_t> newest_state_tick_;
  int refresh_written_ = 0;
  std::unique_ptr<world::Clearance> clearance_;  // of the newest map
  std::optional<bool> map_expected_;
  Csv clearance_csv_;
  bool clearance_open_ = false;
  std::map<std::int64_t, std::vector<WalkerSample>> walkers_;  // by tick, until it is complete
  std::optional<std::int64_t> end_tick_;
  std::vector<Crash> crashes_;  // from sim/events, in order
  bool completed_ = false;      // sim/end said "completed"
  double last_time_s_ = 0.0;
};

}  // namespace uav::recorder
