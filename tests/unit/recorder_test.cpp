// metrics.json from ground truth: distance statistics after settle, tilt, clearance, collisions.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <random>

#include "recorder/metrics.hpp"

namespace uav::recorder {
namespace {

using Json = nlohmann::ordered_json;

// metrics.json read back, its keys in the file's order.
Json parse(const Metrics& m) { return Json::parse(to_json(m)); }

// A crash event as the recorder takes it from sim/events' fields.
Crash crash_event(std::int64_t tick, double time_s, std::uint32_t vehicle_id,
                  const std::string& hit, std::int64_t hit_index, double speed_mps,
                  const std::string& text = "") {
  Crash c;
  c.tick = tick;
  c.time_s = time_s;
  c.vehicle_id = vehicle_id;
  c.kind = "crash";
  c.hit = hit;
  c.hit_index = hit_index;
  c.speed_mps = speed_mps;
  c.clearance_m = -0.01;
  c.position_m = {1.0, 2.0, 1.5};
  c.text = text;
  return c;
}

TickRecord record(std::int64_t k, double dt, double distance, bool saturated) {
  TickRecord r;
  r.tick = k;
  r.time_s = static_cast<double>(k) * dt;
  VehicleSample v;
  v.position_m = {-distance, 0.0, 1.5};
  TargetSample t;
  r.vehicle = v;
  r.target = t;
  r.tilt_saturated = saturated;
  return r;
}

TEST(Metrics, DistanceStatisticsIgnoreTheSettlingTime) {
  // GIVEN 10 s at 100 Hz: 5 s far off (settling), then alternating 1.1 m and 1.3 m.
  std::map<std::int64_t, TickRecord> ticks;
  for (std::int64_t k = 0; k < 1000; ++k) {
    const double d = k < 500 ? 5.0 : (k % 2 ? 1.3 : 1.1);
    ticks[k] = record(k, 0.01, d, k >= 900);
  }
  MetricsConfig c;
  c.settle_s = 5.0;
  const Metrics m = compute_metrics(ticks, c, 1000, 10.0, 2.0);
  // THEN the settling samples do not count: mean 1.2, RMS error 0.1, peak 1.3.
  EXPECT_NEAR(m.distance_mean_m, 1.2, 1e-9);
  EXPECT_NEAR(m.distance_rms_error_m, 0.1, 1e-9);
  EXPECT_NEAR(m.distance_peak_m, 1.3, 1e-12);
  EXPECT_NEAR(m.tilt_saturation_fraction, 0.2, 1e-12);  // 100 of the 500 evaluated ticks
  EXPECT_EQ(m.evaluated_ticks, 500);
  EXPECT_NEAR(m.real_time_factor, 5.0, 1e-12);
  EXPECT_FALSE(m.min_clearance_m.has_value());  // empty world: null
  EXPECT_TRUE(parse(m).at("min_clearance_m").is_null());
}

TEST(Metrics, CollisionsCountContactsNotTicks) {
  // GIVEN clearance dipping below zero twice (each for several ticks) THEN two collisions.
  std::map<std::int64_t, TickRecord> ticks;
  for (std::int64_t k = 0; k < 100; ++k) {
    TickRecord r = record(k, 0.1, 1.2, false);
    r.clearance_m = (k >= 20 && k < 25) || (k >= 60 && k < 70) ? -0.01 : 0.3 - 0.001 * k;
    ticks[k] = r;
  }
  MetricsConfig c;
  c.world_has_obstacles = true;
  const Metrics m = compute_metrics(ticks, c, 100, 10.0, 1.0);
  EXPECT_EQ(m.collisions, 2);
  ASSERT_TRUE(m.min_clearance_m.has_value());
  EXPECT_NEAR(*m.min_clearance_m, -0.01, 1e-12);
}

TEST(Metrics, TiltIsTheAngleOfTheThrustAxis) {
  std::map<std::int64_t, TickRecord> ticks;
  TickRecord r = record(600, 0.01, 1.2, false);
  r.vehicle->euler_rad = {0.3, 0.4, 2.0};
  ticks[600] = r;
  const Metrics m = compute_metrics(ticks, MetricsConfig{}, 600, 6.0, 1.0);
  EXPECT_NEAR(m.max_tilt_rad, std::acos(std::cos(0.3) * std::cos(0.4)), 1e-12);
}

TEST(Streaming, TicksAssembledAsTheyArriveGiveTheMetricsOfTheWholeRun) {
  // GIVEN 100 s at 100 Hz of vehicle, target and debug samples, each tick with a clearance,
  // whose samples arrive out of order: the target's and the controller's up to 40 ticks after
  // the vehicle/state of their tick, in shuffled order
  std::map<std::int64_t, TickRecord> whole;
  for (std::int64_t k = 0; k < 10000; ++k) {
    TickRecord r = record(k, 0.01, 1.2 + 0.1 * std::sin(0.01 * k), k % 97 == 0);
    r.vehicle->euler_rad = {0.001 * (k % 300), 0.002 * (k % 170), 0.0};
    r.vehicle->command_tick = k % 1000 == 999 ? k - 5 : k - 1;
    r.clearance_m = 0.5 + 0.49 * std::cos(0.003 * k) - (k > 7000 && k < 7010 ? 1.0 : 0.0);
    whole[k] = r;
  }
  struct Sample {
    std::int64_t arrives;  // in the order of this key
    int kind;              // 0 vehicle, 1 target, 2 debug
    std::int64_t tick;
  };
  std::mt19937 rng(7);
  std::vector<Sample> samples;
  for (std::int64_t k = 0; k < 10000; ++k) {
    samples.push_back({k * 100, 0, k});
    samples.push_back({k * 100 + static_cast<std::int64_t>(rng() % 4000), 1, k});
    samples.push_back({k * 100 + static_cast<std::int64_t>(rng() % 4000), 2, k});
  }
  std::stable_sort(samples.begin(), samples.end(),
                   [](const Sample& a, const Sample& b) { return a.arrives < b.arrives; });
  // WHEN they go through a TickAssembler with a window of 100 ticks into an accumulator, the
  // clearance taken as each tick is handed on
  MetricsConfig c;
  c.world_has_obstacles = true;
  MetricsAccumulator acc(c);
  TickAssembler ticks(100);
  std::vector<std::int64_t> order;
  const TickAssembler::Sink sink = [&](TickRecord& r) {
    r.clearance_m = whole.at(r.tick).clearance_m;
    order.push_back(r.tick);
    acc.add(r);
  };
  std::size_t most_held = 0;
  for (const Sample& s : samples) {
    const TickRecord& w = whole.at(s.tick);
    TickRecord* r = ticks.at(s.tick, w.time_s);
    ASSERT_NE(r, nullptr) << "tick " << s.tick << " handed on before its samples came";
    if (s.kind == 0) r->vehicle = w.vehicle;
    if (s.kind == 1) r->target = w.target;
    if (s.kind == 2) r->tilt_saturated = w.tilt_saturated;
    if (s.kind == 0) ticks.release(s.tick, sink);
    most_held = std::max(most_held, ticks.held());
  }
  ticks.release_all(sink);
  // THEN every tick was handed on once, in order; at most the window (and the early samples of
  // the ticks after it) was held; and metrics.json is that of the whole run at once, to the byte
  ASSERT_EQ(order.size(), 10000u);
  EXPECT_TRUE(std::is_sorted(order.begin(), order.end()));
  EXPECT_LE(most_held, 150u);
  EXPECT_EQ(ticks.late(), 0u);
  EXPECT_EQ(ticks.last_tick(), 9999);
  const Metrics streamed = acc.result(10000, 100.0, 5.0);
  const Metrics at_once = compute_metrics(whole, c, 10000, 100.0, 5.0);
  EXPECT_EQ(to_json(streamed), to_json(at_once));
  EXPECT_EQ(streamed.collisions, 1);
  EXPECT_EQ(streamed.evaluated_ticks, 9500);
}

TEST(Streaming, ASampleLaterThanTheWindowIsCountedNotKept) {
  TickAssembler ticks(10);
  std::vector<std::int64_t> handed;
  const TickAssembler::Sink sink = [&](TickRecord& r) { handed.push_back(r.tick); };
  for (std::int64_t k = 0; k < 30; ++k) {
    ticks.at(k, 0.01 * k)->vehicle = VehicleSample{};
    ticks.release(k, sink);
  }
  EXPECT_EQ(handed.size(), 20u);  // ticks 0..19: 10 behind the newest, 29
  EXPECT_EQ(ticks.at(5, 0.05), nullptr);
  EXPECT_EQ(ticks.late(), 1u);
  EXPECT_NE(ticks.at(25, 0.25), nullptr);  // still held
  ticks.release_all(sink);
  EXPECT_EQ(handed.size(), 30u);
  EXPECT_EQ(ticks.held(), 0u);
}

TEST(Streaming, InLockstepATickWaitsForEveryWrittenTopicHoweverLate) {
  // GIVEN a run that writes topics 0 (the state) and 1 (a slow writer's), not topic 2
  TickFrontier frontier(3);
  frontier.written(1);
  // WHEN the state is 500 ticks ahead and the slow topic has not come at all
  for (std::int64_t k = 0; k <= 500; ++k) frontier.heard(0, k);
  // THEN no tick is complete: a window would have dropped 300 of the slow topic's samples
  EXPECT_FALSE(frontier.complete_through().has_value());
  // WHEN the slow topic's tick 41 came: it came in its writer's order, so ticks 0..40 are in
  frontier.heard(1, 41);
  EXPECT_EQ(frontier.complete_through(), std::optional<std::int64_t>(40));
  // and the topic nobody writes is never waited for; the frontier only moves forward
  frontier.heard(1, 7);
  EXPECT_EQ(frontier.complete_through(), std::optional<std::int64_t>(40));
  frontier.heard(1, 600);
  EXPECT_EQ(frontier.complete_through(), std::optional<std::int64_t>(499));
}

WriterCounts writer(const std::string& service, int number, bool reported,
                    std::map<std::string, std::uint64_t> written,
                    std::map<std::string, std::uint64_t> received,
                    std::map<std::string, std::uint64_t> superseded = {}) {
  WriterCounts w;
  w.service = service;
  w.executable = "uav_" + service;
  w.number = number;
  w.reported = reported;
  w.written = std::move(written);
  w.received = std::move(received);
  w.superseded = std::move(superseded);
  return w;
}

TEST(Samples, ARestartedWriterIsCountedPerIncarnationAndNeverNegative) {
  // GIVEN a realtime run whose target was killed after 812 samples (no done hello: no counts)
  // and restarted: the second incarnation wrote 1400, all received; the controller superseded
  // 3 target samples (keep-last "newest") and reported it.
  std::vector<WriterCounts> writers = {
      writer("target", 1, false, {}, {{"target/state", 812}, {"target/path", 1}}),
      writer("target", 2, true, {{"target/state", 1400}, {"target/path", 1}},
             {{"target/state", 1400}, {"target/path", 1}}),
      writer("controller", 1, true, {{"control/motors", 2200}}, {{"control/motors", 2200}},
             {{"target/state", 3}, {"vehicle/state", 5}}),
  };
  const SampleAccount a = account_samples(writers);
  // THEN the restart hides no loss and makes none up: written and lost are the reported
  // incarnation's (counting received over both, as before, gave 1400 - 2212 = -812), the dead
  // incarnation's samples are unreported, and superseded is apart from lost.
  EXPECT_EQ(a.written.at("target/state"), 1400u);
  EXPECT_EQ(a.lost.at("target/state"), 0);
  EXPECT_EQ(a.lost.at("target/path"), 0);
  EXPECT_EQ(a.lost_total, 0);
  EXPECT_EQ(a.unreported.at("target/state"), 812u);
  EXPECT_EQ(a.superseded.at("target/state"), 3u);
  EXPECT_EQ(a.superseded_total, 8u);
  // AND metrics.json says so per incarnation: the dead one's counts are null, not a number.
  Metrics m;
  m.samples_received = {{"target/state", 2212}, {"target/path", 2}, {"control/motors", 2200}};
  m.writers = writers;
  const Json json = parse(m);
  EXPECT_EQ(json.at("samples_lost_total"), 0) << json;
  EXPECT_EQ(json.at("samples_unreported"),
            Json::parse(R"({"target/path": 1, "target/state": 812})"))
      << json;
  EXPECT_EQ(json.at("samples_superseded_total"), 8) << json;
  EXPECT_EQ(json.at("samples_by_writer").at("target#1"),
            Json::parse(R"({"executable": "uav_target", "reported": false, "written": null,
                            "received": {"target/path": 1, "target/state": 812}, "lost": null,
                            "superseded": null})"))
      << json;
  EXPECT_EQ(json.at("samples_by_writer").at("target#2").at("executable"), "uav_target") << json;
  EXPECT_EQ(json.at("samples_by_writer").at("target#2").at("reported"), true) << json;
  EXPECT_EQ(to_json(m).find(": -"), std::string::npos) << json;
}

TEST(Samples, AWriterThatReportedMoreThanArrivedLostTheDifference) {
  // GIVEN a writer whose done hello came after a flush that timed out: 10 of its 500 samples
  // never reached the recorder. THEN they are lost, per topic and in all.
  const SampleAccount a = account_samples(
      {writer("sensors", 1, true, {{"sensors/proximity", 500}}, {{"sensors/proximity", 490}})});
  EXPECT_EQ(a.lost.at("sensors/proximity"), 10);
  EXPECT_EQ(a.lost_total, 10);
  EXPECT_TRUE(a.unreported.empty());
}

TEST(Samples, TheKeysExistWhenNothingWasCounted) {
  // A run stopped before any writer reported still has every key (empty objects, zeros).
  const Json json = parse(Metrics{});
  for (const char* key : {"samples_received", "samples_written", "samples_lost",
                          "samples_unreported", "samples_superseded", "samples_by_writer"}) {
    EXPECT_EQ(json.value(key, Json()), Json::object()) << key << "\n" << json;
  }
  for (const char* key : {"samples_lost_total", "samples_superseded_total"}) {
    EXPECT_EQ(json.value(key, Json()), 0) << key << "\n" << json;
  }
}

TEST(Crashes, TheEventsFieldsAreTheCrashAndMakeTheVerdict) {
  // GIVEN a ground crash and an obstacle crash as their events' fields, the texts saying nothing
  // a program could read
  const Crash ground = crash_event(927, 9.27, 1, "ground", -1, 5.3017, "for people");
  const Crash obstacle = crash_event(1200, 12.0, 1, "obstacle", -1, 0.8, "");
  // THEN what was hit is one the dynamics tells; anything else is not (but still a crash)
  EXPECT_TRUE(known_hit(ground.hit) && known_hit(obstacle.hit));
  EXPECT_TRUE(known_hit("walker") && known_hit("vehicle"));
  EXPECT_FALSE(known_hit("water"));
  EXPECT_FALSE(known_hit(""));
  // AND metrics.json has each crash event's fields, whatever its text
  Metrics two;
  two.crashes = {ground, obstacle};
  EXPECT_EQ(parse(two).at("crash_events"), Json::parse(R"json([
              {"tick": 927, "time_s": 9.27, "vehicle_id": 1, "kind": "crash", "hit": "ground",
               "hit_index": -1, "speed_mps": 5.3017, "clearance_m": -0.01,
               "position_m": [1, 2, 1.5], "text": "for people"},
              {"tick": 1200, "time_s": 12, "vehicle_id": 1, "kind": "crash", "hit": "obstacle",
               "hit_index": -1, "speed_mps": 0.8, "clearance_m": -0.01,
               "position_m": [1, 2, 1.5], "text": ""}])json"))
      << to_json(two);
  // AND a run with a crash is crashed whatever else; without, ok only when it completed
  Metrics m;
  EXPECT_EQ(verdict(m), "incomplete");
  m.completed = true;
  EXPECT_EQ(verdict(m), "ok");
  m.crashes.push_back(ground);
  EXPECT_EQ(verdict(m), "crashed");
  const Json json = parse(m);
  EXPECT_EQ(json.at("verdict"), "crashed");
  EXPECT_EQ(json.at("crashes"), 1);
  ASSERT_EQ(json.at("crash_events").size(), 1u) << json;
  EXPECT_EQ(json.at("crash_events")[0].at("hit"), "ground");
  EXPECT_EQ(json.at("crash_events")[0].at("speed_mps"), 5.3017);
  // AND the verdict has a line of its own at the top level: deploy/run.sh greps for it
  EXPECT_NE(to_json(m).find("\n  \"verdict\": \"crashed\",\n"), std::string::npos) << to_json(m);
}

TEST(CommandGaps, TheAgeOfTheHeldCommandAndTheStaleTicks) {
  // GIVEN 100 Hz states whose command is one tick old, except a 30-tick freeze of the controller
  // from tick 50 (the rotors hold command 49) and a cut from tick 90 (command_tick -1)
  std::map<std::int64_t, TickRecord> ticks;
  for (std::int64_t k = 0; k < 120; ++k) {
    TickRecord r = record(k, 0.01, 1.2, false);
    r.vehicle->command_tick = k == 0 ? -1 : (k > 50 && k <= 80 ? 49 : k - 1);
    if (k >= 90) r.vehicle->command_tick = -1;
    ticks[k] = r;
  }
  MetricsConfig c;
  c.dt_s = 0.01;
  c.command_period_ticks = 1;
  const Metrics m = compute_metrics(ticks, c, 120, 1.2, 1.0);
  // THEN the worst age is that of command 88 at tick 119 (the cut holds it as the last), and
  // the stale ticks are those older than two ticks: 51-80 (ages 2..31: 29 of them) and 91-119
  ASSERT_TRUE(m.command_gap_max_s);
  EXPECT_NEAR(*m.command_gap_max_s, (119 - 88) * 0.01, 1e-12);
  EXPECT_EQ(m.stale_command_ticks, 29 + 29);
}

TEST(Tracking, TheTrackAgainstTheTruthTimeLostAndReacquisitions) {
  // GIVEN 10 s at 100 Hz, settling 5 s; a track 3 cm off the person, lost from 6.0 to 6.5 s and
  // from 8.0 s to the end, and walker clearances falling to -0.02 m once (during settling too)
  std::map<std::int64_t, TickRecord> ticks;
  for (std::int64_t k = 0; k < 1000; ++k) {
    TickRecord r = record(k, 0.01, 1.2, false);
    TrackRecord t;
    t.initialised = true;
    t.lost = (k >= 600 && k < 650) || k >= 800;
    t.position_m = math::Vec2(0.03, 0.0);
    r.track = t;
    r.walker_clearance_m = k == 100 ? -0.02 : 0.5;
    ticks[k] = r;
  }
  MetricsConfig c;
  c.dt_s = 0.01;
  c.settle_s = 5.0;
  const Metrics m = compute_metrics(ticks, c, 1000, 10.0, 1.0);
  // THEN the error is 3 cm while tracked, 2.5 s lost in two episodes, one reacquired after 0.5 s
  // and one lost at the end; the walker clearance counts over the whole run
  ASSERT_TRUE(m.tracking);
  EXPECT_NEAR(m.tracking->error_rms_m, 0.03, 1e-12);
  EXPECT_NEAR(m.tracking->error_max_m, 0.03, 1e-12);
  EXPECT_NEAR(m.tracking->time_lost_s, 0.5 + 2.0, 1e-9);
  EXPECT_EQ(m.tracking->lost_episodes, 2);
  EXPECT_NEAR(m.tracking->reacquire_max_s, 0.5, 1e-9);
  EXPECT_NEAR(m.tracking->reacquire_mean_s, 0.5, 1e-9);
  EXPECT_TRUE(m.tracking->lost_at_end);
  ASSERT_TRUE(m.min_walker_clearance_m);
  EXPECT_DOUBLE_EQ(*m.min_walker_clearance_m, -0.02);
  const Json json = parse(m);
  EXPECT_EQ(json.at("tracking").at("lost_episodes"), 2);
  EXPECT_EQ(json.at("min_walker_clearance_m"), -0.02);
  // AND a walker crash event is a crash naming the walker
  Metrics crashed;
  crashed.crashes = {crash_event(5, 0.05, 1, "walker", 3, 0.4)};
  EXPECT_EQ(verdict(crashed), "crashed");
  const Json walker = parse(crashed).at("crash_events").at(0);
  EXPECT_EQ(walker.at("hit"), "walker");
  EXPECT_EQ(walker.at("hit_index"), 3);
}

// ---- several vehicles -------------------------------------------------------------------------

RunMetrics::Vehicle vehicle(std::uint32_t id, double follow_distance_m, std::size_t person = 0) {
  RunMetrics::Vehicle v;
  v.id = id;
  v.person = person;
  v.config.follow_distance_m = follow_distance_m;
  v.config.world_has_obstacles = true;
  v.config.settle_s = 1.0;
  v.config.dt_s = 0.01;
  return v;
}

VehicleSample state_at(std::int64_t k, double x, double y, double z = 1.5) {
  VehicleSample v;
  v.tick = k;
  v.time_s = 0.01 * static_cast<double>(k);
  v.position_m = {x, y, z};
  v.command_tick = k - 1;
  return v;
}

TEST(Vehicles, EachVehicleHasItsOwnMetricsAndTheTeamTheWorst) {
  // GIVEN 10 s at 100 Hz of three vehicles (ids 1, 2 and 7; 1 s of settling), each behind its
  // person: vehicle 1 at 1.2 m (its follow distance), vehicle 2 at 1.1 m and 1.3 m in turn
  // (follow distance 1.2 m), vehicle 7, in formation, at 1.7 m and then 2.0 m from 8 s (follow
  // distance 1.7 m); their clearances 0.5, 0.4 and 0.3 m; vehicle 2 crashes once, on the ground.
  // The vehicles' samples arrive interleaved, vehicle 7's target and debug samples 30 ticks late.
  RunMetrics run({vehicle(1, 1.2), vehicle(2, 1.2, 1), vehicle(7, 1.7)}, 0.25, 50);
  const std::vector<std::uint32_t> ids = {1, 2, 7};
  const auto distance = [](std::size_t i, std::int64_t k) {
    if (i == 0) return 1.2;
    if (i == 1) return k % 2 ? 1.3 : 1.1;
    return k >= 800 ? 2.0 : 1.7;
  };
  const auto y_of = [](std::size_t i) { return 10.0 * static_cast<double>(i); };
  std::vector<std::pair<std::size_t, std::int64_t>> order;  // (vehicle, tick) as handed on
  const RunMetrics::Sink sink = [&](std::size_t i, TickRecord& r) {
    r.clearance_m = 0.5 - 0.1 * static_cast<double>(i);
    order.emplace_back(i, r.tick);
  };
  const auto fill_target = [&](std::size_t i, std::int64_t k) {
    TickRecord* r = run.at(ids[i], k, 0.01 * static_cast<double>(k));
    ASSERT_NE(r, nullptr) << "vehicle " << ids[i] << " tick " << k;
    TargetSample t;
    t.position_m = {distance(i, k), y_of(i), 0.0};
    r->target = t;
    r->tilt_saturated = i == 1 && k >= 500;
  };
  for (std::int64_t k = 0; k < 1000; ++k) {
    for (std::size_t i = 0; i < 3; ++i) {
      TickRecord* r = run.at(ids[i], k, 0.01 * static_cast<double>(k));
      ASSERT_NE(r, nullptr);
      r->vehicle = state_at(k, 0.0, y_of(i));
      if (i < 2) fill_target(i, k);
    }
    if (k >= 30) fill_target(2, k - 30);
    run.release(k, sink);
  }
  for (std::int64_t k = 970; k < 1000; ++k) fill_target(2, k);
  run.release_all(sink);
  Crash ground = crash_event(300, 3.0, 2, "ground", -1, 4.0, "ground at 4 m/s");
  const Metrics m = run.result(1000, 10.0, 2.0, {ground});

  // THEN every tick of every vehicle was handed on once, tick by tick (each tick's vehicles in
  // the run's order), holding at most the window
  ASSERT_EQ(order.size(), 3000u);
  for (std::size_t n = 0; n < order.size(); ++n) {
    ASSERT_EQ(order[n], std::make_pair(n % 3, static_cast<std::int64_t>(n / 3))) << n;
  }
  EXPECT_EQ(run.late(), 0u);
  EXPECT_EQ(run.held(), 0u);
  EXPECT_EQ(run.last_tick(), 999);
  // AND each vehicle's metrics are its own, against its own follow distance
  ASSERT_EQ(m.vehicles.size(), 3u);
  const Metrics& a = m.vehicles[0];
  const Metrics& b = m.vehicles[1];
  const Metrics& c = m.vehicles[2];
  EXPECT_EQ(a.vehicle_id, 1u);
  EXPECT_EQ(b.vehicle_id, 2u);
  EXPECT_EQ(c.vehicle_id, 7u);
  EXPECT_EQ(b.person, 1u);
  EXPECT_EQ(a.evaluated_ticks, 900);
  EXPECT_EQ(c.evaluated_ticks, 900);
  EXPECT_NEAR(a.distance_rms_error_m, 0.0, 1e-12);
  EXPECT_NEAR(b.distance_mean_m, 1.2, 1e-9);
  EXPECT_NEAR(b.distance_rms_error_m, 0.1, 1e-9);
  EXPECT_NEAR(b.distance_peak_m, 1.3, 1e-12);
  EXPECT_NEAR(b.tilt_saturation_fraction, 500.0 / 900.0, 1e-12);
  EXPECT_NEAR(a.tilt_saturation_fraction, 0.0, 1e-12);
  EXPECT_NEAR(c.follow_distance_m, 1.7, 1e-12);
  EXPECT_NEAR(c.distance_peak_m, 2.0, 1e-12);
  EXPECT_NEAR(c.distance_rms_error_m, std::sqrt(200.0 * 0.09 / 900.0), 1e-9);
  ASSERT_TRUE(a.min_clearance_m && b.min_clearance_m && c.min_clearance_m);
  EXPECT_NEAR(*c.min_clearance_m, 0.3, 1e-12);
  EXPECT_TRUE(a.crashes.empty());
  ASSERT_EQ(b.crashes.size(), 1u);
  EXPECT_TRUE(c.crashes.empty());
  // AND the top level is the first vehicle's follow metrics with the whole run's crashes and
  // verdict; the team has the worst of each figure, and the separation of the vehicles (10 m
  // apart, radius 0.25 m: 9.5 m)
  EXPECT_EQ(m.vehicle_id, 1u);
  EXPECT_NEAR(m.distance_peak_m, 1.2, 1e-12);
  ASSERT_EQ(m.crashes.size(), 1u);
  EXPECT_EQ(verdict(m), "crashed");
  ASSERT_TRUE(m.team);
  EXPECT_EQ(m.team->vehicle_count, 3u);
  EXPECT_EQ(m.team->crashes, 1u);
  EXPECT_EQ(m.team->vehicle_contacts, 0);
  ASSERT_TRUE(m.team->min_vehicle_separation_m);
  EXPECT_NEAR(*m.team->min_vehicle_separation_m, 9.5, 1e-12);
  ASSERT_TRUE(m.team->distance_peak_m && m.team->distance_rms_error_m && m.team->min_clearance_m);
  EXPECT_NEAR(*m.team->distance_peak_m, 2.0, 1e-12);
  EXPECT_NEAR(*m.team->distance_rms_error_m, c.distance_rms_error_m, 1e-15);
  EXPECT_NEAR(*m.team->min_clearance_m, 0.3, 1e-12);
  // AND metrics.json says so: one line per vehicle, the team, each crash naming its vehicle
  const std::string json = to_json(m);
  const Json parsed = Json::parse(json);
  EXPECT_NE(json.find("\n  \"vehicles\": [\n    {\"vehicle_id\": 1, \"person\": 0, "
                      "\"follow_distance_m\": 1.2, "),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("\n    {\"vehicle_id\": 2, \"person\": 1, \"follow_distance_m\": 1.2, "
                      "\"height_m\": 1.5, \"distance_mean_m\": 1.2, \"distance_rms_error_m\": 0.1"),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("\"collisions\": 0, \"crashes\": 1, "), std::string::npos) << json;
  EXPECT_NE(json.find("\n    {\"vehicle_id\": 7, "), std::string::npos) << json;
  const Json& team = parsed.at("team");
  EXPECT_EQ(team.at("vehicle_count"), 3) << json;
  EXPECT_EQ(team.at("crashes"), 1) << json;
  EXPECT_EQ(team.at("vehicle_contacts"), 0) << json;
  EXPECT_EQ(team.at("min_vehicle_separation_m"), 9.5) << json;
  EXPECT_EQ(team.at("distance_peak_m"), 2.0) << json;
  ASSERT_EQ(parsed.at("crash_events").size(), 1u) << json;
  EXPECT_EQ(parsed.at("crash_events")[0].at("text"), "ground at 4 m/s") << json;
  EXPECT_EQ(parsed.at("crash_events")[0].at("vehicle_id"), 2) << json;
  EXPECT_EQ(parsed.at("verdict"), "crashed") << json;
}

TEST(Vehicles, ContactsBetweenTwoVehiclesAreCountedOncePerPair) {
  // GIVEN three vehicles of radius 0.3 m on the x axis: 1 at 0, 2 closing in on it and leaving
  // twice (centres 0.5 m apart at the closest: separation -0.1 m, for 20 ticks each time), and 3
  // touching 2 once at the second approach (its centre 0.55 m beyond 2's)
  SeparationAccumulator team(3, 0.3);
  double closest = 1e9;
  std::int64_t ticks_in_contact = 0;
  for (std::int64_t k = 0; k < 300; ++k) {
    const bool near = (k >= 50 && k < 70) || (k >= 200 && k < 220);
    const double x2 = near ? 0.5 : 2.0;
    const double x3 = k >= 200 && k < 210 ? x2 + 0.55 : 5.0;
    const VehicleSample a = state_at(k, 0.0, 0.0), b = state_at(k, x2, 0.0),
                        c = state_at(k, x3, 0.0);
    team.add({&a, &b, &c});
    closest = std::min(closest, std::min(x2 - 0.6, x3 - x2 - 0.6));
    ticks_in_contact += near ? 1 : 0;
  }
  // THEN three contacts: 1-2 twice and 2-3 once, however many ticks each lasted (40 for 1-2),
  // and the smallest separation is 1 and 2's
  EXPECT_EQ(ticks_in_contact, 40);
  EXPECT_EQ(team.contacts(), 3);
  ASSERT_TRUE(team.min_separation_m());
  EXPECT_NEAR(*team.min_separation_m(), -0.1, 1e-12);
  EXPECT_NEAR(*team.min_separation_m(), closest, 1e-12);
  // AND a tick without one vehicle's state leaves that vehicle's pairs out: no contact ends there
  const VehicleSample a = state_at(300, 0.0, 0.0), b = state_at(300, 0.5, 0.0);
  team.add({&a, &b, nullptr});  // 1-2 touch again: a new contact
  team.add({&a, nullptr, nullptr});
  team.add({&a, &b, nullptr});  // still the same contact
  EXPECT_EQ(team.contacts(), 4);
  // AND one vehicle has no separation at all
  SeparationAccumulator alone(1, 0.3);
  alone.add({&a});
  EXPECT_FALSE(alone.min_separation_m());
  EXPECT_EQ(alone.contacts(), 0);
}

TEST(Vehicles, TheSeparationIsTakenFromTheStatesOfTheSameTick) {
  // GIVEN two vehicles 1 m apart every tick but at tick 500, where vehicle 2 is 0.4 m from where
  // vehicle 1 was the tick before: states of different ticks must never be paired. Vehicle 2's
  // states arrive 20 ticks after vehicle 1's, and the map holds every tick back until tick 700
  // (the recorder releases nothing before it), then the rest at the end.
  RunMetrics run({vehicle(1, 1.2), vehicle(2, 1.2)}, 0.25, 100);
  std::vector<std::pair<std::size_t, std::int64_t>> order;
  const RunMetrics::Sink sink = [&](std::size_t i, TickRecord& r) {
    order.emplace_back(i, r.tick);
  };
  const auto x1 = [](std::int64_t k) { return 0.01 * static_cast<double>(k); };
  for (std::int64_t k = 0; k < 1020; ++k) {
    if (k < 1000) run.at(1, k, 0.01 * k)->vehicle = state_at(k, x1(k), 0.0);
    if (k >= 20) {
      const std::int64_t j = k - 20;
      run.at(2, j, 0.01 * j)->vehicle = state_at(j, x1(j) + (j == 500 ? 0.41 : 1.0), 0.0);
    }
    if (k >= 700) run.release(k, sink);
  }
  run.release_all(sink);
  const Metrics m = run.result(1000, 10.0, 1.0, {});
  // THEN the closest the two came is 0.41 - 0.5 at tick 500: one contact
  ASSERT_TRUE(m.team && m.team->min_vehicle_separation_m);
  EXPECT_NEAR(*m.team->min_vehicle_separation_m, 0.41 - 0.5, 1e-12);
  EXPECT_EQ(m.team->vehicle_contacts, 1);
  // AND the ticks were handed on tick by tick even when hundreds came at once
  ASSERT_EQ(order.size(), 2000u);
  for (std::size_t n = 0; n < order.size(); ++n) {
    ASSERT_EQ(order[n], std::make_pair(n % 2, static_cast<std::int64_t>(n / 2))) << n;
  }
}

TEST(Vehicles, OneVehicleGivesTheMetricsOfBefore) {
  // GIVEN one vehicle's ticks, through the run's metrics and through one accumulator as before
  std::map<std::int64_t, TickRecord> whole;
  for (std::int64_t k = 0; k < 2000; ++k) {
    TickRecord r = record(k, 0.01, 1.2 + 0.05 * std::sin(0.02 * k), k % 31 == 0);
    r.vehicle->command_tick = k - 1;
    r.clearance_m = 0.4 + 0.3 * std::cos(0.01 * k);
    whole[k] = r;
  }
  MetricsConfig c;
  c.world_has_obstacles = true;
  c.settle_s = 5.0;
  RunMetrics::Vehicle v;
  v.id = 1;
  v.config = c;
  RunMetrics run({v}, 0.25, 200);
  for (const auto& [k, r] : whole) {
    TickRecord* t = run.at(1, k, r.time_s);
    ASSERT_NE(t, nullptr);
    *t = r;
    run.release(k, {});
  }
  run.release_all({});
  const Crash crash = crash_event(1500, 15.0, 1, "obstacle", -1, 0.8);
  Metrics alone = compute_metrics(whole, c, 2000, 20.0, 2.0);
  alone.crashes = {crash};
  const Metrics m = run.result(2000, 20.0, 2.0, {crash});
  // THEN metrics.json is the same up to the new keys, which name the one vehicle and no
  // separation
  const std::string json = to_json(m), before = to_json(alone);
  const std::size_t cut = json.find(",\n  \"vehicles\": [");
  ASSERT_NE(cut, std::string::npos) << json;
  EXPECT_EQ(json.substr(0, cut), before.substr(0, before.find(",\n  \"vehicles\": [")));
  const Json team = Json::parse(json).at("team");
  EXPECT_EQ(team.at("vehicle_count"), 1) << json;
  EXPECT_EQ(team.at("crashes"), 1) << json;
  EXPECT_EQ(team.at("vehicle_contacts"), 0) << json;
  EXPECT_TRUE(team.at("min_vehicle_separation_m").is_null()) << json;
  EXPECT_TRUE(team.at("distance_peak_m").is_number()) << json;
  ASSERT_EQ(m.vehicles.size(), 1u);
  EXPECT_EQ(m.vehicles[0].distance_rms_error_m, m.distance_rms_error_m);
  EXPECT_EQ(m.vehicles[0].crashes.size(), 1u);
}

TEST(Vehicles, ASampleOfAVehicleTheRunHasNotIsCountedNotKept) {
  RunMetrics run({vehicle(3, 1.2), vehicle(4, 1.2)}, 0.25, 10);
  EXPECT_EQ(run.at(5, 0, 0.0), nullptr);
  EXPECT_EQ(run.unknown(), 1u);
  EXPECT_NE(run.at(4, 0, 0.0), nullptr);
  EXPECT_EQ(run.index_of(4), std::optional<std::size_t>(1));
  EXPECT_FALSE(run.index_of(1));
  EXPECT_THROW(RunMetrics({vehicle(3, 1.2), vehicle(3, 1.2)}, 0.25), std::invalid_argument);
}

TEST(Crashes, AnotherVehicleIsACrashNamingIt) {
  // GIVEN the crash event of vehicle 3 touching vehicle 12 (hit_index: the other's vehicle_id)
  Metrics m;
  m.crashes = {crash_event(640, 6.4, 3, "vehicle", 12, 0.8, "vehicle 12 at 0.8 m/s")};
  // THEN metrics.json names both vehicles
  const Json e = parse(m).at("crash_events").at(0);
  EXPECT_EQ(e.at("vehicle_id"), 3) << to_json(m);
  EXPECT_EQ(e.at("hit"), "vehicle") << to_json(m);
  EXPECT_EQ(e.at("hit_index"), 12) << to_json(m);
  EXPECT_EQ(e.at("speed_mps"), 0.8) << to_json(m);
}

}  // namespace
}  // namespace uav::recorder
