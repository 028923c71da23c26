#include "recorder/metrics.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace uav::recorder {

double horizontal_distance(const VehicleSample& v, const TargetSample& t) {
  return (v.position_m.head<2>() - t.position_m.head<2>()).norm();
}

void MetricsAccumulator::add(const TickRecord& r) {
  const std::int64_t tick = r.tick;
  ++ticks_;
  if (r.vehicle) {
    // The command the rotors held in this tick's state; -1 after one: cut, so as old as the
    // last one.
    if (r.vehicle->command_tick >= 0) last_command_ = r.vehicle->command_tick;
    if (last_command_ >= 0) {
      const std::int64_t age = tick - last_command_;
      m_.command_gap_max_s =
          std::max(m_.command_gap_max_s.value_or(0.0), static_cast<double>(age) * c_.dt_s);
      if (age > c_.command_period_ticks + 1) ++m_.stale_command_ticks;
    }
  }
  if (r.vehicle) {
    // Tilt: the angle between body z and world z, cos = cos(roll) cos(pitch).
    const double tilt = std::acos(std::clamp(
        std::cos(r.vehicle->euler_rad.x()) * std::cos(r.vehicle->euler_rad.y()), -1.0, 1.0));
    if (r.time_s >= c_.settle_s) m_.max_tilt_rad = std::max(m_.max_tilt_rad, tilt);
  }
  // Clearance and collisions count over the whole run: a crash during settling still counts.
  if (r.clearance_m) {
    m_.min_clearance_m = std::min(m_.min_clearance_m.value_or(*r.clearance_m), *r.clearance_m);
    const bool contact = *r.clearance_m < 0.0;
    if (contact && !in_contact_) ++m_.collisions;
    in_contact_ = contact;
  }
  if (r.walker_clearance_m) {
    m_.min_walker_clearance_m =
        std::min(m_.min_walker_clearance_m.value_or(*r.walker_clearance_m), *r.walker_clearance_m);
  }
  if (r.time_s < c_.settle_s) return;
  if (r.estimate && r.vehicle) add_estimate(*r.estimate, *r.vehicle);
  if (r.track && r.target) add_track(*r.track, *r.target, r.time_s);
  if (r.tilt_saturated) {
    ++debug_ticks_;
    saturated_ += *r.tilt_saturated ? 1 : 0;
  }
  if (!r.vehicle || !r.target) return;
  const double d = horizontal_distance(*r.vehicle, *r.target);
  sum_ += d;
  sum_sq_ += (d - c_.follow_distance_m) * (d - c_.follow_distance_m);
  m_.distance_peak_m = std::max(m_.distance_peak_m, d);
  m_.altitude_max_error_m =
      std::max(m_.altitude_max_error_m,
               std::abs(r.vehicle->position_m.z() - (r.target->position_m.z() + c_.height_m)));
  ++n_;
}

void MetricsAccumulator::add_estimate(const EstimateRecord& e, const VehicleSample& truth) {
  const math::Vec3 dp = truth.position_m - e.vehicle.position_m;
  const math::Vec3 dv = truth.velocity_mps - e.vehicle.velocity_mps;
  // The world-frame rotation taking the estimate to the truth: the filter's attitude error.
  const Eigen::AngleAxisd da(math::rotation_from_euler(truth.euler_rad) *
                             math::rotation_from_euler(e.vehicle.euler_rad).transpose());
  const math::Vec3 dtheta = da.angle() * da.axis();
  ++est_.ticks;
  est_p2_ += dp.squaredNorm();
  est_v2_ += dv.squaredNorm();
  est_a2_ += da.angle() * da.angle();
  est_.position_max_m = std::max(est_.position_max_m, dp.norm());
  est_.velocity_max_mps = std::max(est_.velocity_max_mps, dv.norm());
  est_.attitude_max_rad = std::max(est_.attitude_max_rad, std::abs(da.angle()));
  const Eigen::LLT<Eigen::Matrix<double, 9, 9>> llt(e.covariance);
  if (llt.info() != Eigen::Success) return;  // the truth passed through: no covariance
  Eigen::Matrix<double, 9, 1> err;
  err << dp, dv, dtheta;
  const double nees = err.dot(llt.solve(err));
  ++est_.nees_ticks;
  nees_sum_ += nees;
  if (nees >= 2.700 && nees <= 19.023) ++nees_in_;  // chi-square, 9 dof, 2.5 % and 97.5 %
}

void MetricsAccumulator::add_track(const TrackRecord& t, const TargetSample& truth, double time_s) {
  ++trk_.ticks;
  const bool lost = t.lost || !t.initialised;
  if (lost) {
    trk_.time_lost_s += c_.dt_s;
    if (!lost_since_s_) {
      lost_since_s_ = time_s;
      ++trk_.lost_episodes;
    }
    return;
  }
  if (lost_since_s_) {
    const double took = time_s - *lost_since_s_;
    trk_.reacquire_max_s = std::max(trk_.reacquire_max_s, took);
    trk_reacquired_sum_ += took;
    ++trk_reacquired_;
    lost_since_s_.reset();
  }
  const double e = (t.position_m - truth.position_m.head<2>()).norm();
  trk_e2_ += e * e;
  ++trk_n_;
  trk_.error_max_m = std::max(trk_.error_max_m, e);
}

Metrics MetricsAccumulator::result(std::int64_t steps, double sim_time_s,
                                   double wall_time_s) const {
  Metrics m = m_;
  m.follow_distance_m = c_.follow_distance_m;
  m.height_m = c_.height_m;
  m.scenario = c_.scenario;
  m.seed = c_.seed;
  m.steps = steps;
  m.sim_time_s = sim_time_s;
  m.wall_time_s = wall_time_s;
  m.real_time_factor = wall_time_s > 0.0 ? sim_time_s / wall_time_s : 0.0;
  m.evaluated_ticks = n_;
  if (n_ > 0) {
    m.distance_mean_m = sum_ / static_cast<double>(n_);
    m.distance_rms_error_m = std::sqrt(sum_sq_ / static_cast<double>(n_));
  }
  if (trk_.ticks > 0) {
    TrackingMetrics t = trk_;
    if (trk_n_ > 0) t.error_rms_m = std::sqrt(trk_e2_ / static_cast<double>(trk_n_));
    if (trk_reacquired_ > 0) {
      t.reacquire_mean_s = trk_reacquired_sum_ / static_cast<double>(trk_reacquired_);
    }
    t.lost_at_end = lost_since_s_.has_value();
    m.tracking = t;
  }
  if (est_.ticks > 0) {
    EstimationMetrics e = est_;
    const double n = static_cast<double>(est_.ticks);
    e.position_rms_m = std::sqrt(est_p2_ / n);
    e.velocity_rms_mps = std::sqrt(est_v2_ / n);
    e.attitude_rms_rad = std::sqrt(est_a2_ / n);
    if (est_.nees_ticks > 0) {
      e.nees_mean = nees_sum_ / static_cast<double>(est_.nees_ticks);
      e.nees_within_95 = static_cast<double>(nees_in_) / static_cast<double>(est_.nees_ticks);
    }
    m.estimation = e;
  }
  if (debug_ticks_ > 0) {
    m.tilt_saturation_fraction =
        static_cast<double>(saturated_) / static_cast<double>(debug_ticks_);
  }
  if (!c_.world_has_obstacles) m.min_clearance_m.reset();
  return m;
}

Metrics compute_metrics(const std::map<std::int64_t, TickRecord>& ticks, const MetricsConfig& c,
                        std::int64_t steps, double sim_time_s, double wall_time_s) {
  MetricsAccumulator a(c);
  for (const auto& [tick, r] : ticks) a.add(r);
  return a.result(steps, sim_time_s, wall_time_s);
}

TickRecord* TickAssembler::at(std::int64_t tick, double time_s) {
  last_tick_ = std::max(last_tick_.value_or(tick), tick);
  if (released_through_ && tick <= *released_through_) {
    ++late_;
    return nullptr;
  }
  TickRecord& r = pending_[tick];
  r.tick = tick;
  r.time_s = time_s;
  return &r;
}

void TickAssembler::release_through(std::int64_t through, const Sink& sink) {
  while (!pending_.empty() && pending_.begin()->first <= through) {
    auto node = pending_.extract(pending_.begin());
    released_through_ = node.key();
    sink(node.mapped());
  }
  // A tick none of whose samples came is handed on as nothing: later samples of it are late.
  if (!released_through_ || *released_through_ < through) released_through_ = through;
}

void TickAssembler::release_all(const Sink& sink) {
  while (!pending_.empty()) {
    auto node = pending_.extract(pending_.begin());
    released_through_ = node.key();
    sink(node.mapped());
  }
}

void TickFrontier::heard(std::size_t topic, std::int64_t tick) {
  std::optional<std::int64_t>& n = newest_.at(topic);
  n = std::max(n.value_or(tick), tick);
  written_[topic] = true;
}

std::optional<std::int64_t> TickFrontier::complete_through() const {
  std::optional<std::int64_t> through;
  for (std::size_t i = 0; i < newest_.size(); ++i) {
    if (!written_[i]) continue;
    if (!newest_[i]) return std::nullopt;
    through = std::min(through.value_or(*newest_[i] - 1), *newest_[i] - 1);
  }
  return through;
}

bool known_hit(const std::string& hit) {
  return hit == "ground" || hit == "obstacle" || hit == "walker" || hit == "vehicle";
}

SeparationAccumulator::SeparationAccumulator(std::size_t vehicles, double radius_m)
    : n_(vehicles), radius_m_(radius_m), touching_(vehicles * (vehicles - (vehicles > 0)) / 2) {}

void SeparationAccumulator::add(const std::vector<const VehicleSample*>& states) {
  std::size_t pair = 0;
  for (std::size_t i = 0; i < n_; ++i) {
    for (std::size_t j = i + 1; j < n_; ++j, ++pair) {
      const VehicleSample* a = i < states.size() ? states[i] : nullptr;
      const VehicleSample* b = j < states.size() ? states[j] : nullptr;
      if (a == nullptr || b == nullptr) continue;
      const double d = (a->position_m - b->position_m).norm() - 2.0 * radius_m_;
      min_ = std::min(min_.value_or(d), d);
      const bool touching = d < 0.0;
      if (touching && !touching_[pair]) ++contacts_;
      touching_[pair] = touching;
    }
  }
}

RunMetrics::RunMetrics(std::vector<Vehicle> vehicles, double vehicle_radius_m, std::int64_t window)
    : window_(window), separation_(vehicles.size(), vehicle_radius_m) {
  if (vehicles.empty()) throw std::invalid_argument("RunMetrics: a run has at least one vehicle");
  for (Vehicle& v : vehicles) {
    if (!index_.emplace(v.id, vehicles_.size()).second) {
      throw std::invalid_argument("RunMetrics: vehicle_id " + std::to_string(v.id) + " twice");
    }
    MetricsConfig c = v.config;
    vehicles_.push_back(
        Slot{std::move(v), TickAssembler(window), MetricsAccumulator(std::move(c))});
  }
}

std::optional<std::size_t> RunMetrics::index_of(std::uint32_t vehicle_id) const {
  const auto it = index_.find(vehicle_id);
  if (it == index_.end()) return std::nullopt;
  return it->second;
}

TickRecord* RunMetrics::at(std::uint32_t vehicle_id, std::int64_t tick, double time_s) {
  const auto i = index_of(vehicle_id);
  if (!i) {
    ++unknown_;
    return nullptr;
  }
  return vehicles_[*i].ticks.at(tick, time_s);
}

void RunMetrics::hand_on(std::optional<std::int64_t> through, const Sink& sink) {
  std::vector<const VehicleSample*> states(vehicles_.size(), nullptr);
  std::vector<std::optional<VehicleSample>> kept(vehicles_.size());
  while (true) {
    std::optional<std::int64_t> next;  // the earliest tick any vehicle holds
    for (const Slot& v : vehicles_) {
      if (const auto t = v.ticks.first_held()) next = std::min(next.value_or(*t), *t);
    }
    if (!next || (through && *next > *through)) return;
    for (std::size_t i = 0; i < vehicles_.size(); ++i) {
      Slot& v = vehicles_[i];
      kept[i].reset();
      // Through `next` only: the record of tick `next`, if this vehicle has one.
      v.ticks.release_through(*next, [&](TickRecord& r) {
        if (sink) sink(i, r);
        v.metrics.add(r);
        kept[i] = r.vehicle;
      });
      states[i] = kept[i] ? &*kept[i] : nullptr;
    }
    separation_.add(states);
  }
}

void RunMetrics::release_through(std::int64_t through, const Sink& sink) {
  hand_on(through, sink);
  // A tick none of whose samples came is handed on as nothing: later samples of it are late.
  for (Slot& v : vehicles_) v.ticks.release_through(through, [](TickRecord&) {});
}

void RunMetrics::release_all(const Sink& sink) { hand_on(std::nullopt, sink); }

std::uint64_t RunMetrics::late() const {
  std::uint64_t n = 0;
  for (const Slot& v : vehicles_) n += v.ticks.late();
  return n;
}

std::size_t RunMetrics::held() const {
  std::size_t n = 0;
  for (const Slot& v : vehicles_) n += v.ticks.held();
  return n;
}

std::optional<std::int64_t> RunMetrics::last_tick() const {
  std::optional<std::int64_t> last;
  for (const Slot& v : vehicles_) {
    if (const auto t = v.ticks.last_tick()) last = std::max(last.value_or(*t), *t);
  }
  return last;
}

Metrics RunMetrics::result(std::int64_t steps, double sim_time_s, double wall_time_s,
                           const std::vector<Crash>& crashes) const {
  std::vector<Metrics> each;
  TeamMetrics team;
  team.vehicle_count = vehicles_.size();
  team.crashes = crashes.size();
  team.vehicle_contacts = separation_.contacts();
  team.min_vehicle_separation_m = separation_.min_separation_m();
  for (const Slot& v : vehicles_) {
    Metrics m = v.metrics.result(steps, sim_time_s, wall_time_s);
    m.vehicle_id = v.spec.id;
    m.person = v.spec.person;
    for (const Crash& c : crashes) {
      if (c.vehicle_id == v.spec.id) m.crashes.push_back(c);
    }
    if (m.evaluated_ticks > 0) {
      team.distance_peak_m =
          std::max(team.distance_peak_m.value_or(m.distance_peak_m), m.distance_peak_m);
      team.distance_rms_error_m = std::max(
          team.distance_rms_error_m.value_or(m.distance_rms_error_m), m.distance_rms_error_m);
    }
    if (m.min_clearance_m) {
      team.min_clearance_m =
          std::min(team.min_clearance_m.value_or(*m.min_clearance_m), *m.min_clearance_m);
    }
    each.push_back(std::move(m));
  }
  Metrics top = each.front();
  top.crashes = crashes;
  top.vehicles = std::move(each);
  top.team = team;
  return top;
}

std::string verdict(const Metrics& m) {
  if (!m.crashes.empty()) return "crashed";
  return m.completed ? "ok" : "incomplete";
}

namespace {

using Json = nlohmann::ordered_json;

// A text as metrics.json has it: a byte that is not UTF-8 (a hand-written scenario name) becomes
// U+FFFD rather than making the file unreadable.
std::string dump(const Json& j) { return j.dump(-1, ' ', false, Json::error_handler_t::replace); }

// A figure to 9 significant digits, as metrics.json has always given them (a comparison of two
// runs is not swayed by the last bits of a sum); null when it is not finite.
Json number(double v) {
  if (!std::isfinite(v)) return nullptr;
  char text[32];
  std::snprintf(text, sizeof text, "%.9g", v);
  return std::strtod(text, nullptr);
}
Json number(const std::optional<double>& v) { return v ? number(*v) : Json(nullptr); }

// A reported writer's loss per topic: written - received, over every topic of either.
std::map<std::string, std::int64_t> lost_of(const WriterCounts& w) {
  std::map<std::string, std::int64_t> lost;
  for (const auto& [topic, n] : w.written) lost[topic] += static_cast<std::int64_t>(n);
  for (const auto& [topic, n] : w.received) lost[topic] -= static_cast<std::int64_t>(n);
  return lost;
}

Json estimation_json(const std::optional<EstimationMetrics>& estimation) {
  if (!estimation) return nullptr;
  const EstimationMetrics& e = *estimation;
  const bool nees = e.nees_ticks > 0;
  return {{"ticks", e.ticks},
          {"position_rms_m", number(e.position_rms_m)},
          {"position_max_m", number(e.position_max_m)},
          {"velocity_rms_mps", number(e.velocity_rms_mps)},
          {"velocity_max_mps", number(e.velocity_max_mps)},
          {"attitude_rms_rad", number(e.attitude_rms_rad)},
          {"attitude_max_rad", number(e.attitude_max_rad)},
          {"nees_ticks", e.nees_ticks},
          {"nees_mean", nees ? number(e.nees_mean) : Json(nullptr)},
          {"nees_within_95", nees ? number(e.nees_within_95) : Json(nullptr)}};
}

Json tracking_json(const std::optional<TrackingMetrics>& tracking) {
  if (!tracking) return nullptr;
  const TrackingMetrics& t = *tracking;
  return {{"ticks", t.ticks},
          {"error_rms_m", number(t.error_rms_m)},
          {"error_max_m", number(t.error_max_m)},
          {"time_lost_s", number(t.time_lost_s)},
          {"lost_episodes", t.lost_episodes},
          {"reacquire_max_s", number(t.reacquire_max_s)},
          {"reacquire_mean_s", number(t.reacquire_mean_s)},
          {"lost_at_end", t.lost_at_end}};
}

// A crash event of metrics.json: the event's fields (the text only for people).
Json crash_json(const Crash& c) {
  return {{"tick", c.tick},
          {"time_s", number(c.time_s)},
          {"vehicle_id", c.vehicle_id},
          {"kind", c.kind},
          {"hit", c.hit},
          {"hit_index", c.hit_index},
          {"speed_mps", number(c.speed_mps)},
          {"clearance_m", number(c.clearance_m)},
          {"position_m", Json::array({number(c.position_m.x()), number(c.position_m.y()),
                                      number(c.position_m.z())})},
          {"text", c.text}};
}

// The keys metrics.json's top level and each of its vehicles share, in three runs: the distance
// to the person (with no tick after settle, a run stopped early, its figures do not exist) and
// the clearance, ...
void add_distance(const Metrics& m, Json& j) {
  const bool evaluated = m.evaluated_ticks > 0;
  j["distance_mean_m"] = evaluated ? number(m.distance_mean_m) : Json(nullptr);
  j["distance_rms_error_m"] = evaluated ? number(m.distance_rms_error_m) : Json(nullptr);
  j["distance_peak_m"] = evaluated ? number(m.distance_peak_m) : Json(nullptr);
  j["min_clearance_m"] = number(m.min_clearance_m);
  j["collisions"] = m.collisions;
}
// ... the flight (commands, tilt, altitude) ...
void add_flight(const Metrics& m, Json& j) {
  j["command_gap_max_s"] = number(m.command_gap_max_s);
  j["stale_command_ticks"] = m.stale_command_ticks;
  j["tilt_saturation_fraction"] = number(m.tilt_saturation_fraction);
  j["max_tilt_rad"] = number(m.max_tilt_rad);
  j["altitude_max_error_m"] = number(m.altitude_max_error_m);
  j["evaluated_ticks"] = m.evaluated_ticks;
}
// ... and the estimator's, the tracker's and the walkers'.
void add_estimates(const Metrics& m, Json& j) {
  j["estimation"] = estimation_json(m.estimation);
  j["tracking"] = tracking_json(m.tracking);
  j["min_walker_clearance_m"] = number(m.min_walker_clearance_m);
}

// One vehicle's object of metrics.json's vehicles: the top level's keys.
Json vehicle_json(const Metrics& m) {
  Json j = {{"vehicle_id", m.vehicle_id},
            {"person", m.person},
            {"follow_distance_m", number(m.follow_distance_m)},
            {"height_m", number(m.height_m)}};
  add_distance(m, j);
  j["crashes"] = m.crashes.size();
  add_flight(m, j);
  add_estimates(m, j);
  return j;
}

Json team_json(const std::optional<TeamMetrics>& team) {
  if (!team) return nullptr;
  const TeamMetrics& t = *team;
  return {{"vehicle_count", t.vehicle_count},
          {"crashes", t.crashes},
          {"vehicle_contacts", t.vehicle_contacts},
          {"min_vehicle_separation_m", number(t.min_vehicle_separation_m)},
          {"distance_peak_m", number(t.distance_peak_m)},
          {"distance_rms_error_m", number(t.distance_rms_error_m)},
          {"min_clearance_m", number(t.min_clearance_m)}};
}

// metrics.json's layout: the top level and each object and array in it one entry per line (a
// diff of two runs shows the figures that changed, and the file stays short enough to print at
// the end of a run), anything deeper on one line.
void layout(const Json& j, int depth, std::string& out) {
  if (!j.is_structured() || j.empty()) {
    out += dump(j);
    return;
  }
  const bool lines = depth < 2;
  const std::string indent = lines ? "\n" + std::string(2 * (depth + 1), ' ') : " ";
  out += j.is_object() ? '{' : '[';
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it != j.begin()) out += ',';
    if (it != j.begin() || lines) out += indent;
    if (j.is_object()) out += dump(it.key()) + ": ";
    layout(*it, depth + 1, out);
  }
  if (lines) out += "\n" + std::string(2 * depth, ' ');
  out += j.is_object() ? '}' : ']';
}

}  // namespace

SampleAccount account_samples(const std::vector<WriterCounts>& writers) {
  SampleAccount a;
  for (const WriterCounts& w : writers) {
    if (!w.reported) {
      for (const auto& [topic, n] : w.received) a.unreported[topic] += n;
      continue;
    }
    for (const auto& [topic, n] : w.written) a.written[topic] += n;
    for (const auto& [topic, n] : lost_of(w)) {
      a.lost[topic] += n;
      a.lost_total += n;
    }
    for (const auto& [topic, n] : w.superseded) {
      a.superseded[topic] += n;
      a.superseded_total += n;
    }
  }
  return a;
}

std::map<std::string, std::string> headline(const Metrics& m) {
  Json j;
  add_distance(m, j);
  add_estimates(m, j);
  std::map<std::string, std::string> out = {{"verdict", verdict(m)},
                                            {"crashes", std::to_string(m.crashes.size())},
                                            {"sim_time_s", dump(number(m.sim_time_s))},
                                            {"evaluated_ticks", std::to_string(m.evaluated_ticks)}};
  for (const char* key : {"distance_mean_m", "distance_rms_error_m", "distance_peak_m",
                          "min_clearance_m", "min_walker_clearance_m"}) {
    out[key] = dump(j[key]);
  }
  return out;
}

std::string to_json(const Metrics& m) {
  Json j = {{"scenario", m.scenario},
            {"seed", m.seed},
            {"follow_distance_m", number(m.follow_distance_m)}};
  add_distance(m, j);
  j["verdict"] = verdict(m);
  j["crashes"] = m.crashes.size();
  j["crash_events"] = Json::array();
  for (const Crash& c : m.crashes) j["crash_events"].push_back(crash_json(c));
  add_flight(m, j);
  j["sim_time_s"] = number(m.sim_time_s);
  j["wall_time_s"] = m.recovered ? Json(nullptr) : number(m.wall_time_s);
  j["steps"] = m.steps;
  j["real_time_factor"] = m.recovered ? Json(nullptr) : number(m.real_time_factor);
  j["recovered_from"] = m.recovered ? Json{{"file", m.recovered->file},
                                           {"finished", m.recovered->finished},
                                           {"through_s", number(m.recovered->through_s)}}
                                    : Json(nullptr);
  j["samples_received"] = m.samples_received;
  // Per writer incarnation, so a service restarted mid-run neither hides a loss nor shows a
  // negative one: each incarnation's loss is its own written - received, and one that never
  // reported its counts (killed) is unreported, not guessed.
  const SampleAccount a = account_samples(m.writers);
  j["samples_written"] = a.written;
  j["samples_lost"] = a.lost;
  j["samples_lost_total"] = a.lost_total;
  j["samples_unreported"] = a.unreported;
  j["samples_superseded"] = a.superseded;
  j["samples_superseded_total"] = a.superseded_total;
  std::map<std::string, const WriterCounts*> writers;  // by "service#number", sorted
  for (const WriterCounts& w : m.writers) {
    writers[w.service + "#" + std::to_string(w.number)] = &w;
  }
  j["samples_by_writer"] = Json::object();
  for (const auto& [name, w] : writers) {
    // A writer that never reported: what it wrote and lost is unknown (null), not zero.
    const auto reported = [&](Json counts) { return w->reported ? counts : Json(nullptr); };
    j["samples_by_writer"][name] = {
        {"executable", w->executable},     {"reported", w->reported},
        {"written", reported(w->written)}, {"received", w->received},
        {"lost", reported(lost_of(*w))},   {"superseded", reported(w->superseded)}};
  }
  j["service_time_us_per_tick"] = Json::object();
  for (const auto& [service, t] : m.service_time) {
    j["service_time_us_per_tick"][service] = {{"step", number(t.step_us_per_tick)},
                                              {"wait", number(t.wait_us_per_tick)}};
  }
  add_estimates(m, j);
  // Every vehicle's follow metrics, one per line, and the team's.
  j["vehicles"] = Json::array();
  for (const Metrics& v : m.vehicles) j["vehicles"].push_back(vehicle_json(v));
  j["team"] = team_json(m.team);
  std::string out;
  layout(j, 0, out);
  return out + "\n";
}

}  // namespace uav::recorder
