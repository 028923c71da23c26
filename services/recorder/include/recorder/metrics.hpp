// The metrics of a run (docs/ARCHITECTURE.md, "metrics.json"), from ground truth: vehicle/state
// and target/state of the same tick, control/debug for the tilt saturation. Plain inputs, no DDS.
// Computed as the run goes (TickAssembler, MetricsAccumulator), so the recorder keeps nothing
// per tick, however long the run.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "uav/types.hpp"

namespace uav::recorder {

// The estimator's output at a tick: the sample it flies on and the 9 x 9 covariance of position,
// velocity and attitude (a world-frame small rotation).
struct EstimateRecord {
  VehicleSample vehicle;
  Eigen::Matrix<double, 9, 9> covariance = Eigen::Matrix<double, 9, 9>::Zero();
};

// The tracker's person at a tick (target/estimate).
struct TrackRecord {
  bool initialised = false;
  bool lost = true;
  math::Vec2 position_m = math::Vec2::Zero();
};

struct TickRecord {
  std::int64_t tick = 0;
  double time_s = 0.0;
  std::optional<VehicleSample> vehicle;
  std::optional<TargetSample> target;
  std::optional<bool> tilt_saturated;        // from control/debug
  std::optional<double> clearance_m;         // surface to nearest occupied voxel (obstacle worlds)
  std::optional<EstimateRecord> estimate;    // vehicle/estimate (runs with an estimator)
  std::optional<TrackRecord> track;          // target/estimate (runs with a tracker)
  std::optional<double> walker_clearance_m;  // surface to the nearest walker (worlds with walkers)
};

// The tracker's person against the truth, after settle_s: the horizontal error of the track while
// it is not lost (RMS, largest), the time it was lost (or not yet started), the lost episodes and
// how long each took to be reacquired (largest, mean; an episode still running at the end is
// counted in lost_at_end, not in the reacquisition times).
struct TrackingMetrics {
  std::int64_t ticks = 0;
  double error_rms_m = 0.0, error_max_m = 0.0;
  double time_lost_s = 0.0;
  std::int64_t lost_episodes = 0;
  double reacquire_max_s = 0.0, reacquire_mean_s = 0.0;
  bool lost_at_end = false;
};

// The estimate against the truth, after settle_s: RMS and largest error of position [m],
// velocity [m/s] and attitude (the angle of R_true R_est^T [rad]), and, where the covariance is
// positive definite (not the truth passed through), the normalised estimation error squared of
// the 9 errors: its mean (9 for a consistent filter) and the fraction of ticks inside its
// two-sided 95 % chi-square bounds [2.70, 19.02].
struct EstimationMetrics {
  std::int64_t ticks = 0;
  double position_rms_m = 0.0, position_max_m = 0.0;
  double velocity_rms_mps = 0.0, velocity_max_mps = 0.0;
  double attitude_rms_rad = 0.0, attitude_max_rad = 0.0;
  std::int64_t nees_ticks = 0;
  double nees_mean = 0.0;
  double nees_within_95 = 0.0;
};

struct MetricsConfig {
  std::string scenario;
  std::uint32_t seed = 0;
  double follow_distance_m = 1.2;
  double height_m = 1.5;
  double settle_s = 5.0;
  bool world_has_obstacles = false;
  double dt_s = 0.01;                     // one tick
  std::int64_t command_period_ticks = 1;  // the controller's period
};

// A crash as the dynamics told it on sim/events (kind "crash"), read from the event's fields,
// never its text: the vehicle that crashed (the event's vehicle_id), what it hit ("ground",
// "obstacle", "walker" or "vehicle"), which one (hit_index: the walker's index in world.walkers,
// the other vehicle's vehicle_id, -1 for the ground and the map), speed, clearance and position.
using Crash = ContactSample;
// Whether a crash's hit is one the dynamics tells (a crash with another is still a crash).
bool known_hit(const std::string& hit);

// One writer incarnation: a service's participant, which writes its hello and its samples (a
// service restarted in a run is a second incarnation of its role). Its done hello gives what it
// wrote and, per topic it read keep-last, the samples it never took; the recorder counts what it
// received from it.
struct WriterCounts {
  std::string service;  // its role, or "unannounced": samples from a participant with no hello
  std::string executable;
  int number = 1;         // which incarnation of the service: 1, 2, ...
  bool reported = false;  // it said done: written and superseded are its final counts
  std::map<std::string, std::uint64_t> written;     // per topic
  std::map<std::string, std::uint64_t> received;    // per topic, by the recorder
  std::map<std::string, std::uint64_t> superseded;  // per topic it read
};

// The sample accounting of a run, per topic, from its writers.
struct SampleAccount {
  std::map<std::string, std::uint64_t> written;  // by the writers that reported
  // Per reported writer, written - received; summed. Never negative while the counts are right
  // (a reliable keep-all reader cannot receive more than was written).
  std::map<std::string, std::int64_t> lost;
  std::int64_t lost_total = 0;
  // Received from writers that never reported (died, or were stopped): their loss is unknown.
  std::map<std::string, std::uint64_t> unreported;
  std::map<std::string, std::uint64_t> superseded;  // summed over the readers that reported
  std::uint64_t superseded_total = 0;
};
SampleAccount account_samples(const std::vector<WriterCounts>& writers);

// The vehicles of a run together (metrics.json's team): the crashes of all, the contacts between
// two vehicles (each counted once per pair, however many ticks it lasts), the smallest distance
// between two vehicles' surfaces over the whole run (null with one vehicle), and the worst
// vehicle's peak distance, RMS distance error (null when no vehicle has a tick after settling)
// and clearance (null in an empty world).
struct TeamMetrics {
  std::size_t vehicle_count = 1;
  std::size_t crashes = 0;
  std::int64_t vehicle_contacts = 0;
  std::optional<double> min_vehicle_separation_m;
  std::optional<double> distance_peak_m;
  std::optional<double> distance_rms_error_m;
  std::optional<double> min_clearance_m;
};

// Where the figures of a metrics.json made after the run come from (uav_metrics): the recording
// read, whether it was finished (its summary there) and the latest log time in it.
struct Recovery {
  std::string file;
  bool finished = false;
  double through_s = 0.0;
};

struct Metrics {
  std::uint32_t vehicle_id = 0;    // whose follow metrics these are
  std::size_t person = 0;          // the person it follows (0: the target section's)
  double follow_distance_m = 0.0;  // the reference distances: its follow point's
  double height_m = 0.0;           // (the controller section's, plus its formation offset)
  double distance_mean_m = 0.0;
  double distance_rms_error_m = 0.0;
  double distance_peak_m = 0.0;
  std::optional<double> min_clearance_m;  // null in an empty world
  int collisions = 0;                     // contacts: clearance falling below zero
  std::vector<Crash> crashes;             // set by the recorder from sim/events
  bool completed = false;                 // the run reached its end marker as "completed"
  // The rotors' command against the state (vehicle/state command_tick): its largest age, and the
  // ticks flown on a command older than one controller period plus a tick (realtime: a late or
  // lost controller; lockstep: never). Unset before the first command.
  std::optional<double> command_gap_max_s;
  std::int64_t stale_command_ticks = 0;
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
  // Per writer incarnation: what it said it wrote against what came from it (to_json derives
  // samples_written, samples_lost, samples_unreported and samples_superseded from these).
  std::vector<WriterCounts> writers;
  // Per service: wall microseconds per stepped tick in its step and waiting for its inputs
  // (from the done hellos; the cost of each part of the run, for tools/bench).
  struct ServiceTime {
    double step_us_per_tick = 0.0;
    double wait_us_per_tick = 0.0;
  };
  std::map<std::string, ServiceTime> service_time;
  // Set by uav_metrics: then the wall time and the real-time factor are unknown (null).
  std::optional<Recovery> recovered;
  std::optional<EstimationMetrics> estimation;   // runs with an estimator
  std::optional<TrackingMetrics> tracking;       // runs with a tracker
  std::optional<double> min_walker_clearance_m;  // worlds with walkers: the whole run
  // The run's metrics (RunMetrics::result): the follow metrics of each vehicle, in the run's order
  // (each with its own crashes), and of the team. The top level's follow metrics are the first
  // vehicle's; its crashes are every vehicle's.
  std::vector<Metrics> vehicles;
  std::optional<TeamMetrics> team;
};

// Horizontal distance vehicle-target: the report's 2D distance (section 5.1).
double horizontal_distance(const VehicleSample& v, const TargetSample& t);

// The metrics, a tick at a time: add() each tick's record once, in increasing tick order (the
// order of the sums, so the figures are those of one pass over the whole run), then result().
// Holds a few numbers, nothing per tick.
class MetricsAccumulator {
 public:
  explicit MetricsAccumulator(MetricsConfig c) : c_(std::move(c)) {}
  void add(const TickRecord& r);
  Metrics result(std::int64_t steps, double sim_time_s, double wall_time_s) const;
  std::int64_t ticks() const { return ticks_; }

 private:
  void add_estimate(const EstimateRecord& e, const VehicleSample& truth);
  MetricsConfig c_;
  Metrics m_;  // the running maxima, minima and counts
  double sum_ = 0.0, sum_sq_ = 0.0;
  std::int64_t n_ = 0, saturated_ = 0, debug_ticks_ = 0, ticks_ = 0;
  bool in_contact_ = false;
  std::int64_t last_command_ = -1;
  // Estimation: sums of squares and the NEES over the ticks after settle with an estimate.
  EstimationMetrics est_;
  double est_p2_ = 0.0, est_v2_ = 0.0, est_a2_ = 0.0, nees_sum_ = 0.0;
  std::int64_t nees_in_ = 0;
  // Tracking.
  void add_track(const TrackRecord& t, const TargetSample& truth, double time_s);
  TrackingMetrics trk_;
  double trk_e2_ = 0.0, trk_reacquired_sum_ = 0.0;
  std::int64_t trk_n_ = 0, trk_reacquired_ = 0;
  std::optional<double> lost_since_s_;
};

// The same over a whole run at once (the records in tick order).
Metrics compute_metrics(const std::map<std::int64_t, TickRecord>& ticks, const MetricsConfig& c,
                        std::int64_t steps, double sim_time_s, double wall_time_s);

// Puts each tick's record together from the samples of its topics, which arrive in any order,
// and hands it on, in tick order, once it is complete: when the vehicle/state of a tick `window`
// ticks later has arrived, or at the end (release_all). In lockstep the dynamics steps past
// tick k only when tick k's answers are in, and the other samples of tick k were written before
// them, so `window` ticks (2 s at 100 Hz) leave a wide margin; a sample later than that (a
// stalled realtime run) is counted in late() and left out. Holds about `window` records.
class TickAssembler {
 public:
  using Sink = std::function<void(TickRecord&)>;
  explicit TickAssembler(std::int64_t window = 200) : window_(window) {}
  // The record of `tick` to fill in; nullptr when that tick was handed on already.
  TickRecord* at(std::int64_t tick, double time_s);
  // Hands on every tick up to newest_vehicle_tick - window, in order.
  void release(std::int64_t newest_vehicle_tick, const Sink& sink) {
    release_through(newest_vehicle_tick - window_, sink);
  }
  // Hands on every tick up to `through`, in order; a sample of one of them after this is late.
  void release_through(std::int64_t through, const Sink& sink);
  // Hands on every tick still held (the end of the run).
  void release_all(const Sink& sink);
  std::uint64_t late() const { return late_; }
  std::size_t held() const { return pending_.size(); }
  // The highest tick any sample named; unset before the first.
  std::optional<std::int64_t> last_tick() const { return last_tick_; }
  // The earliest tick held; unset when none is.
  std::optional<std::int64_t> first_held() const {
    return pending_.empty() ? std::nullopt : std::optional<std::int64_t>(pending_.begin()->first);
  }

 private:
  std::int64_t window_;
  std::map<std::int64_t, TickRecord> pending_;
  std::optional<std::int64_t> released_through_;  // every tick up to this was handed on
  std::optional<std::int64_t> last_tick_;
  std::uint64_t late_ = 0;
};

// Lockstep: how far every sample of a tick has come. Each topic a tick's record is made of comes
// in its writer's order (reliable, keep-all), so once a sample of tick k+1 of a topic came, none
// of tick k or before is still on its way. A tick is complete once every topic the run writes has
// come past it; a topic the run does not write is not waited for.
class TickFrontier {
 public:
  explicit TickFrontier(std::size_t topics) : newest_(topics), written_(topics, false) {}
  // A sample of tick `tick` on topic `topic` came (so the run writes it).
  void heard(std::size_t topic, std::int64_t tick);
  // The run writes `topic` (a service's hello says so), whether or not a sample of it came yet.
  void written(std::size_t topic) { written_.at(topic) = true; }
  // Every tick up to this one is complete; unset while a topic the run writes has not come yet.
  std::optional<std::int64_t> complete_through() const;

 private:
  std::vector<std::optional<std::int64_t>> newest_;
  std::vector<bool> written_;
};

// The vehicles against each other, a tick at a time: add() the vehicles' states of each tick once,
// in increasing tick order. The separation of two vehicles is the distance between their centres
// less 2 radius_m (two spheres of vehicle.radius_m, as the dynamics has them); below zero they
// touch, and the dynamics tells a crash. A contact is counted once per pair when it begins.
class SeparationAccumulator {
 public:
  SeparationAccumulator(std::size_t vehicles, double radius_m);
  // One state per vehicle, in the run's order; nullptr: none of that vehicle at this tick (its
  // pairs are left out of the tick, and their contact state kept).
  void add(const std::vector<const VehicleSample*>& states);
  std::optional<double> min_separation_m() const { return min_; }
  std::int64_t contacts() const { return contacts_; }

 private:
  std::size_t n_;
  double radius_m_;
  std::optional<double> min_;
  std::vector<bool> touching_;  // per pair (i, j), i < j
  std::int64_t contacts_ = 0;
};

// Every vehicle of a run: per vehicle (by vehicle_id) a TickAssembler and a MetricsAccumulator, and
// the team's separation from the vehicles' states of the same tick. The ticks are handed on tick
// by tick, each tick of every vehicle (in the run's order) before the next tick of any, so the
// per-tick files come out in the same order whenever the samples came. Holds about `window`
// records per vehicle, nothing per tick beyond.
class RunMetrics {
 public:
  struct Vehicle {
    std::uint32_t id = 1;
    std::size_t person = 0;  // the person it follows
    MetricsConfig config;
  };
  // Sees each complete record (the index of its vehicle in the run), before the metrics take it:
  // the recorder adds its ground truth (clearance) there.
  using Sink = std::function<void(std::size_t vehicle, TickRecord&)>;
  RunMetrics(std::vector<Vehicle> vehicles, double vehicle_radius_m, std::int64_t window = 200);
  // The record of vehicle `vehicle_id` at `tick` to fill in; nullptr when that tick was handed on
  // already (late()) or the run has no vehicle of that id (unknown()).
  TickRecord* at(std::uint32_t vehicle_id, std::int64_t tick, double time_s);
  // Hands on every tick up to newest_vehicle_tick - window, in order (realtime: a sample later
  // than that is late, and left out).
  void release(std::int64_t newest_vehicle_tick, const Sink& sink) {
    release_through(newest_vehicle_tick - window_, sink);
  }
  // Hands on every tick up to `through`, in order (lockstep: the caller knows that every sample
  // of those ticks came).
  void release_through(std::int64_t through, const Sink& sink);
  // Hands on every tick still held (the end of the run).
  void release_all(const Sink& sink);
  std::optional<std::size_t> index_of(std::uint32_t vehicle_id) const;
  std::size_t size() const { return vehicles_.size(); }
  std::uint64_t late() const;
  std::uint64_t unknown() const { return unknown_; }
  std::size_t held() const;
  std::optional<std::int64_t> last_tick() const;
  // metrics.json's figures: the first vehicle's follow metrics at the top level, every crash of
  // the run (crash events of a vehicle_id the run has not count in the run's only), each
  // vehicle's metrics with its own crashes, and the team's.
  Metrics result(std::int64_t steps, double sim_time_s, double wall_time_s,
                 const std::vector<Crash>& crashes) const;

 private:
  struct Slot {
    Vehicle spec;
    TickAssembler ticks;
    MetricsAccumulator metrics;
  };
  // Hands on every held tick up to `through` (all: unset), tick by tick.
  void hand_on(std::optional<std::int64_t> through, const Sink& sink);
  std::vector<Slot> vehicles_;
  std::map<std::uint32_t, std::size_t> index_;
  std::int64_t window_;
  SeparationAccumulator separation_;
  std::uint64_t unknown_ = 0;
};

// "crashed" (any crash), "incomplete" (no completed end marker), else "ok".
std::string verdict(const Metrics& m);

std::string to_json(const Metrics& m);

// The verdict and headline figures of metrics.json, each as metrics.json writes it (null where
// it has null): run.mcap's "metrics" Metadata record.
std::map<std::string, std::string> headline(const Metrics& m);

}  // namespace uav::recorder
