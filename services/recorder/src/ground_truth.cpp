#include "recorder/ground_truth.hpp"

#include <octomap/OcTree.h>

#include <cmath>
#include <iostream>
#include <set>
#include <tuple>
#include <utility>

#include "uav/convert.hpp"
#include "uav/walkers.hpp"
#include "uav/world.hpp"

namespace uav::recorder {

MetricsConfig metrics_config(const Scenario& s, std::size_t i) {
  MetricsConfig c;
  const TargetConfig& person = s.target_of(i);
  const ControllerConfig controller = s.controller_of(i);
  c.scenario = s.run.name;
  c.seed = person.kind == TargetKind::kPlanner ? person.seed : s.run.seed;
  // The horizontal distance of its follow point from the person: behind and to the side.
  c.follow_distance_m = std::hypot(controller.follow_distance_m, controller.lateral_offset_m);
  c.height_m = controller.height_m;
  c.settle_s = s.run.settle_s;
  c.world_has_obstacles = !s.world.empty();
  c.dt_s = s.run.dt();
  c.command_period_ticks = s.period_ticks("controller");
  return c;
}

namespace {

// Every vehicle of the run, in its order, for the metrics.
std::vector<RunMetrics::Vehicle> metrics_vehicles(const Scenario& s) {
  std::vector<RunMetrics::Vehicle> out;
  for (std::size_t i = 0; i < s.vehicle_count(); ++i) {
    const VehicleSpec v = s.vehicle_spec(i);
    out.push_back({v.id, v.person, metrics_config(s, i)});
  }
  return out;
}

}  // namespace

GroundTruth::GroundTruth(const Scenario& s, std::string dir, Written written, std::string program)
    : s_(s),
      dir_(std::move(dir)),
      written_(std::move(written)),
      program_(std::move(program)),
      metrics_(metrics_vehicles(s), s.vehicle.radius_m, kTickWindow),
      clearance_csv_(dir_ + "/vehicle_clearance.csv", "tick,time_s,clearance_m",
                     s.vehicle_count() > 1) {}

GroundTruth::~GroundTruth() = default;

void GroundTruth::take(const msg::SimClock& m) {
  last_time_s_ = m.time_s();
  if (m.end_of_run()) end_tick_ = m.tick();
}

void GroundTruth::take(const msg::VehicleState& m) {
  if (TickRecord* r = metrics_.at(m.vehicle_id(), m.tick(), m.time_s())) r->vehicle = from_msg(m);
  heard(kStateTopic, m.tick());
  release_ticks();
}

// A crash is taken from the event's fields (the text is for people); one that hit something
// the dynamics does not tell of is still a crash, with a warning.
void GroundTruth::take(const msg::SimEvent& m) {
  if (m.kind().to_string() != "crash") return;
  Crash c = from_msg(m);
  if (!known_hit(c.hit)) {
    std::cerr << program_ << ": warning: a crash of vehicle " << c.vehicle_id << " at tick "
              << c.tick << " hit \"" << c.hit
              << "\", none of ground, obstacle, walker or vehicle (text: " << c.text << ")\n";
  }
  crashes_.push_back(std::move(c));
}

void GroundTruth::take(const msg::SimEnd& m) {
  completed_ = m.reason().to_string() == "completed";
}

void GroundTruth::take(const msg::OctomapMsg& m) {
  map_bytes_ = m.data();
  // The ground truth of every tick from here on is measured against this map (it comes
  // latched before tick 0; the ticks wait for it, see release_ticks).
  clearance_ = std::make_unique<world::Clearance>(*world::from_bytes(map_bytes_));
  if (!clearance_open_) {
    clearance_csv_.open(s_.run.csv);
    clearance_open_ = true;
  }
  release_ticks();
}

// The world's walkers of a tick, kept until the tick is complete (complete()).
// world/walkers is one of the metrics topics: in lockstep a tick waits for its walkers.
void GroundTruth::take(const msg::WalkerStates& m) {
  walkers_[m.tick()] = from_msg(m).walkers;
  heard(kWalkersTopic, m.tick());
}

void GroundTruth::take(const msg::TargetState& m) {
  if (TickRecord* r = metrics_.at(m.vehicle_id(), m.tick(), m.time_s())) r->target = from_msg(m);
  heard(1, m.tick());
}

void GroundTruth::take(const msg::ControlDebug& m) {
  if (TickRecord* r = metrics_.at(m.vehicle_id(), m.tick(), m.time_s())) {
    r->tilt_saturated = m.tilt_saturated();
  }
  heard(2, m.tick());
}

void GroundTruth::take(const msg::VehicleEstimate& m) {
  heard(3, m.tick());
  if (TickRecord* r = metrics_.at(m.vehicle_id(), m.tick(), m.time_s())) {
    EstimateRecord e;
    e.vehicle = from_msg(m);
    for (int i = 0; i < 9; ++i) {
      for (int j = 0; j < 9; ++j) e.covariance(i, j) = m.covariance()[9 * i + j];
    }
    r->estimate = e;
  }
}

void GroundTruth::take(const msg::TargetTrack& m) {
  heard(4, m.tick());
  if (TickRecord* r = metrics_.at(m.vehicle_id(), m.tick(), m.time_s())) {
    TrackRecord t;
    t.initialised = m.initialised();
    t.lost = m.lost();
    t.position_m = math::Vec2(m.position_m()[0], m.position_m()[1]);
    r->track = t;
  }
}

void GroundTruth::flush() {
  if (clearance_open_) clearance_csv_.flush();
}

void GroundTruth::flush_quietly() noexcept {
  try {
    flush();
  } catch (const std::exception&) {
    // The disk is full or failing: the file keeps what it took.
  }
}

// Whether a service of the run writes the map (the world): then the ticks wait for it. Asked
// once the first tick is in, when every service's hello is (readiness comes before tick 0).
bool GroundTruth::map_expected() {
  if (!map_expected_) {
    map_expected_ = false;
    for (const std::string& topic : written_()) {
      if (topic == "world/octomap") map_expected_ = true;
    }
  }
  return *map_expected_;
}

// A sample of kMetricTopics[i] came.
void GroundTruth::heard(std::size_t i, std::int64_t tick) {
  frontier_.heard(i, tick);
  if (i == kStateTopic) newest_state_tick_ = std::max(newest_state_tick_.value_or(tick), tick);
}

// The metrics topics some service of the run writes (asked again every kWrittenRefresh vehicle
// states: a hello is rare, the list a copy).
void GroundTruth::note_writers() {
  if (refresh_written_-- > 0) return;
  refresh_written_ = kWrittenRefresh;
  for (const std::string& topic : written_()) {
    for (std::size_t t = 0; t < kMetricTopics.size(); ++t) {
      if (topic == kMetricTopics[t]) frontier_.written(t);
    }
  }
}

// Hands on the complete ticks, unless the map their clearance is measured against is still to
// come. In lockstep a tick is complete once every metrics topic the run writes has come past
// it: a topic's samples come in its writer's order, so none of that tick is still on its way,
// however slow any reader or writer was (late means wait, never drop). In realtime a writer
// may die and never come past a tick: a tick is complete kTickWindow behind the newest
// vehicle/state, and a sample later than that is late (counted, left out).
void GroundTruth::release_ticks() {
  if (!newest_state_tick_ || (!clearance_ && map_expected())) return;
  const auto sink = [this](std::size_t vehicle, TickRecord& r) { complete(vehicle, r); };
  if (s_.run.mode == TimeMode::kRealtime) {
    metrics_.release(*newest_state_tick_, sink);
    return;
  }
  note_writers();
  if (const auto through = frontier_.complete_through()) metrics_.release_through(*through, sink);
}

// One complete tick of vehicle `vehicle` (its index in the run): its ground-truth clearance
// (vehicle.radius_m from the vehicle's surface to the nearest occupied voxel of the map, not
// from the beams) to vehicle_clearance.csv, in tick order (each tick's vehicles in the run's
// order); the metrics take it next. Nothing of it is kept.
void GroundTruth::complete(std::size_t vehicle, TickRecord& r) {
  if (r.vehicle && clearance_) {
    r.clearance_m = clearance_->clearance(r.vehicle->position_m, s_.vehicle.radius_m);
    clearance_csv_.row_of(s_.vehicle_spec(vehicle).id, r.tick, r.time_s, *r.clearance_m);
  }
  // Against the world's walkers of the tick (world/walkers; in realtime, where one was missed,
  // the newest before it). The ticks come in order, so the older ones are done with.
  auto it = walkers_.upper_bound(r.tick);
  if (it == walkers_.begin()) return;
  --it;
  walkers_.erase(walkers_.begin(), it);
  if (r.vehicle && !it->second.empty()) {
    r.walker_clearance_m =
        *walker_clearance(it->second, r.vehicle->position_m) - s_.vehicle.radius_m;
  }
}

// "vehicle_id 1, 2, 3": the run's vehicles, for messages.
std::string GroundTruth::vehicle_ids() const {
  std::string ids;
  for (std::size_t i = 0; i < s_.vehicle_count(); ++i) {
    ids += (i ? ", " : "vehicle_id ") + std::to_string(s_.vehicle_spec(i).id);
  }
  return ids;
}

Metrics GroundTruth::finish(double wall_time_s) {
  // The ticks still held (the last few, or all when the map never came).
  metrics_.release_all([this](std::size_t vehicle, TickRecord& r) { complete(vehicle, r); });
  if (metrics_.late() > 0) {
    std::cerr << program_ << ": warning: " << metrics_.late()
              << " sample(s) came after their tick was complete (realtime: more than "
              << kTickWindow << " ticks after it) and are not in metrics.json\n";
  }
  if (metrics_.unknown() > 0) {
    std::cerr << program_ << ": warning: " << metrics_.unknown()
              << " sample(s) named a vehicle_id that is none of the run's vehicles ("
              << vehicle_ids() << " in " << s_.file
              << "); they are in the CSV files and run.mcap, not in metrics.json\n";
  }
  if (!map_bytes_.empty()) write_footprint();
  const std::int64_t steps = end_tick_.value_or(metrics_.last_tick().value_or(0));
  Metrics m = metrics_.result(steps, last_time_s_, wall_time_s, crashes_);
  m.completed = completed_;
  return m;
}

// At the end: vehicle_clearance.csv closed, and the map's footprint.
void GroundTruth::write_footprint() {
  const std::unique_ptr<octomap::OcTree> map = world::from_bytes(map_bytes_);
  // Occupied leaves projected to the plane, one row per cell, for the 2D figures.
  std::set<std::tuple<double, double, double>> cells;
  for (auto it = map->begin_leafs(), end = map->end_leafs(); it != end; ++it) {
    if (map->isNodeOccupied(*it)) cells.emplace(it.getX(), it.getY(), it.getSize());
  }
  Csv footprint(dir_ + "/world_footprint.csv", "x_m,y_m,size_m");
  footprint.open(s_.run.csv);
  for (const auto& [x, y, size] : cells) footprint.row(x, y, size);
  clearance_csv_.close();
  clearance_open_ = false;
  footprint.close();
}

}  // namespace uav::recorder
