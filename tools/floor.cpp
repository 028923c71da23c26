// uav_floor: the compute floor of a run. The step function of every role the scenario has
// (services/<role>/include/<role>/step.hpp, the same the DDS nodes and the composed process call)
// driven by the lockstep data flow of docs/ARCHITECTURE.md in one thread of one process, without
// DDS: at tick k dynamics publishes the states of k; each role due at k (its period_ticks) steps
// on the newest sample at or before k of each kCurrent input and the newest before k of each
// kPrevious input, in an order where every kCurrent input is written before it is read (world,
// then dynamics' contacts, sensors, estimator, target, detector, tracker, avoidance, controller);
// dynamics then applies the
// controller's thrusts of k (on the controller's ticks) and integrates to k+1. What a run costs
// beyond this is transport and waiting.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include "avoidance/step.hpp"
#include "controller/step.hpp"
#include "detector/step.hpp"
#include "dynamics/step.hpp"
#include "estimator/step.hpp"
#include "sensors/step.hpp"
#include "target/planner.hpp"
#include "target/scripted.hpp"
#include "target/step.hpp"
#include "tracker/step.hpp"
#include "uav/csv.hpp"
#include "uav/fatal.hpp"
#include "uav/scenario.hpp"
#include "uav/world.hpp"
#include "world/step.hpp"

namespace uav {
namespace {

const char* kUsage =
    "usage: uav_floor SCENARIO_FILE [--runs N] [--vehicle-state FILE]\n"
    "Runs the step function of every role of the scenario (dynamics, world, sensors, target,\n"
    "estimator, detector, tracker, avoidance, controller: the same the services call) in the\n"
    "lockstep data flow of one run, each role on its own period, in one process without DDS,\n"
    "and prints the microseconds per tick of each role, the total, the real-time factor\n"
    "(simulated / wall time) and the distance mean after run.settle_s; medians over N runs\n"
    "(default 3). Every vehicle of the run (vehicles:) is stepped; the distance is the first\n"
    "vehicle's. Setup (map, path planning) is not timed.\n"
    "--vehicle-state FILE: writes the first run's vehicle/state samples to FILE as the recorder\n"
    "writes vehicle_state.csv (same header, same numbers): a lockstep run of the same scenario\n"
    "file records the same bytes.\n";

using Clock = std::chrono::steady_clock;

// Accumulates the wall time of one role's calls.
struct Meter {
  Clock::duration total{};
  template <class F>
  auto operator()(F&& f) {
    const auto start = Clock::now();
    if constexpr (std::is_void_v<decltype(f())>) {
      f();
      total += Clock::now() - start;
    } else {
      auto result = f();
      total += Clock::now() - start;
      return result;
    }
  }
  double us_per_tick(std::int64_t ticks) const {
    return std::chrono::duration<double, std::micro>(total).count() / static_cast<double>(ticks);
  }
};

// The roles, in the order the timing lists them.
enum Role {
  kDynamics,
  kWorld,
  kSensors,
  kTarget,
  kEstimator,
  kDetector,
  kTracker,
  kAvoidance,
  kController,
  kRoles
};
const char* const kRoleNames[kRoles] = {"dynamics", "world",     "sensors",
                                        "target",   "estimator", "detector",
                                        "tracker",  "avoidance", "controller"};

struct RunResult {
  double role_us[kRoles] = {};
  double total_us = 0;  // per tick, the whole loop
  double real_time_factor = 0;
  double distance_mean_m = 0;
};

// A topic of one vehicle as lockstep delivers it: the newest sample written at or before the tick
// (what a kCurrent input takes, on its writer's period) and the newest written before it (a
// kPrevious input's; none at tick 0).
template <class T>
struct Topic {
  std::optional<T> newest, before;
  void next_tick() { before = newest; }
};

// A person: scripted or planned, as the executable playing the target role walks it.
class Person {
 public:
  Person(const Scenario& s, const TargetConfig& c, const octomap::OcTree& map) {
    const std::string& exe = s.services.executables.at("target");
    const bool planned = exe == "uav_target_planner" ||
                         (exe != "uav_target_scripted" && c.kind == TargetKind::kPlanner);
    if (planned) {
      const target::PlannedPath path = target::plan_path(map, c);
      planned_.emplace(path.smoothed, c.speed_mps, c.start_delay_s);
    } else {
      scripted_.emplace(c, c.speed_mps * s.run.duration_s + 10.0);
    }
  }
  TargetSample at(double time_s) const {
    return planned_ ? planned_->at(time_s) : scripted_->at(time_s);
  }

 private:
  std::optional<target::PathWalker> planned_;
  std::optional<target::ScriptedTarget> scripted_;
};

// What the runs share: the scenario, the maps and the people (set up once, not timed).
struct Setup {
  explicit Setup(const Scenario& scenario) : s(scenario) {
    // The world role's map as its readers get it from world/octomap (in bytes); in a run without
    // a world role, none (the planner plans in free space, the detector sees through it).
    if (s.services.has("world")) map = world::from_bytes(world::to_bytes(*world::map(s)));
    if (s.services.has("target")) {
      const std::unique_ptr<octomap::OcTree> planned_in =
          map ? world::from_bytes(world::to_bytes(*map))
              : std::make_unique<octomap::OcTree>(s.world.resolution_m);
      for (std::size_t p = 0; p < s.people_count(); ++p) {
        people.emplace_back(s, s.person(p), *planned_in);
      }
    }
  }
  const Scenario& s;
  std::unique_ptr<octomap::OcTree> map;
  std::vector<Person> people;
};

// One vehicle's roles (the services keep a step per vehicle) and the topics between them.
struct VehicleLoop {
  VehicleLoop(const Setup& setup, std::size_t i) {
    const Scenario& s = setup.s;
    if (s.services.has("sensors")) sensors.emplace(s, *setup.map, i);  // (it needs the world)
    if (s.services.has("target")) {
      target.emplace(s, i, [&setup](std::size_t p, double t) { return setup.people[p].at(t); });
    }
    if (s.services.has("estimator")) {
      if (s.services.executables.at("estimator") == "uav_estimator_truth") {
        truth.emplace();
      } else {
        estimator.emplace(s, i);
      }
    }
    if (s.services.has("detector")) detector.emplace(s, setup.map.get(), i);
    if (s.services.has("tracker")) tracker.emplace(s, i);
    if (s.services.has("avoidance")) avoidance.emplace(s, i);
    controller.emplace(s, i);
  }
  void next_tick() {
    state.next_tick();
    proximity.next_tick();
    imu.next_tick();
    fix.next_tick();
    altimeter.next_tick();
    estimate.next_tick();
    person.next_tick();
    detections.next_tick();
    track.next_tick();
    command.next_tick();
    motors.next_tick();
  }
  // The vehicle the controller, avoidance and tracker fly on: the estimate in a run with an
  // estimator, else the truth.
  const VehicleSample& flown() {
    if (truth || estimator) {
      flown_ = pose_of(*estimate.newest);
      return flown_;
    }
    return *state.newest;
  }

  std::optional<sensors::Step> sensors;
  std::optional<target::Step> target;
  std::optional<estimator::Step> estimator;
  std::optional<estimator::TruthStep> truth;
  std::optional<detector::Step> detector;
  std::optional<tracker::Step> tracker;
  std::optional<avoidance::Step> avoidance;
  std::optional<controller::Step> controller;

  Topic<VehicleSample> state;
  Topic<ProximitySample> proximity;
  Topic<ImuSample> imu;
  Topic<PositionFixSample> fix;
  Topic<AltimeterSample> altimeter;
  Topic<EstimateSample> estimate;
  Topic<TargetSample> person;
  Topic<DetectionsSample> detections;
  Topic<TrackSample> track;
  Topic<AvoidanceSample> command;
  Topic<controller::StepOutputs> motors;
  VehicleSample flown_;
};

// The sample a step needs and the lockstep run would wait for.
template <class T>
const T& need(const std::optional<T>& sample, const char* role, const char* topic, std::int64_t k) {
  if (!sample) {
    throw std::runtime_error(std::string(role) + " needs " + topic + " at tick " +
                             std::to_string(k) + ", and no role of the scenario wrote one");
  }
  return *sample;
}

RunResult run_once(const Setup& setup, std::vector<VehicleSample>* record) {
  const Scenario& s = setup.s;
  if (!s.services.has("controller")) {
    throw std::runtime_error(s.file + ": no controller: nothing commands the rotors");
  }
  const double dt = s.run.dt();
  const std::int64_t ticks = s.run.ticks();
  std::uint32_t period[kRoles] = {1};
  for (int r = kWorld; r < kRoles; ++r) period[r] = s.period_ticks(kRoleNames[r]);
  // The tick a role's step runs for: the stamp of its first kCurrent input.
  const auto tick_of = [&](Role r, std::int64_t tick, double time_s, std::size_t i) {
    return TickInfo{tick, time_s, dt * period[r], i};
  };

  dynamics::Step plant(s);
  if (setup.map) plant.set_map(*setup.map);
  // The world role, once for the run: the walker mover of the executable playing it.
  std::optional<world::Step> world_role;
  if (s.services.has("world")) {
    std::unique_ptr<world::Mover> mover;
    if (s.services.executables.at("world") == "uav_world_shadow") {
      mover = std::make_unique<world::ShadowMover>(s.world, world::shadow_start_s(s));
    } else {
      mover = std::make_unique<world::ScenarioMover>(s.world);
    }
    world_role.emplace(std::move(mover));
  }
  std::vector<std::unique_ptr<VehicleLoop>> vehicles;
  for (std::size_t i = 0; i < s.vehicle_count(); ++i) {
    vehicles.push_back(std::make_unique<VehicleLoop>(setup, i));
  }
  const std::size_t n = vehicles.size();
  const auto serial = [](std::size_t count, const std::function<void(std::size_t)>& job) {
    for (std::size_t i = 0; i < count; ++i) job(i);
  };

  Meter meter[kRoles];
  double distance_sum = 0.0;
  std::int64_t distance_n = 0;
  const auto start = Clock::now();
  for (std::int64_t k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * dt;
    const auto due = [&](Role r) { return k % period[r] == 0; };
    for (auto& v : vehicles) v->next_tick();
    // Dynamics publishes the state of tick k of every vehicle; the world answers k with its
    // walkers; dynamics tells the contacts begun, against them.
    const dynamics::StepOutputs published = meter[kDynamics]([&] { return plant.publish(k); });
    for (std::size_t i = 0; i < n; ++i) vehicles[i]->state.newest = published.states[i];
    if (record) record->insert(record->end(), published.states.begin(), published.states.end());
    std::vector<WalkerSample> walkers;
    if (world_role) {
      meter[kWorld]([&] {
        world::StepInputs in;
        if (world_role->needs_vehicles()) in.vehicles = published.states;
        walkers = world_role->step(in, tick_of(kWorld, k, t, 0)).walkers.walkers;
      });
    }
    if (k > 0) meter[kDynamics]([&] { plant.contacts(k, published.states, walkers); });

    for (std::size_t i = 0; i < n && vehicles[i]->sensors && due(kSensors); ++i) {
      VehicleLoop& v = *vehicles[i];
      meter[kSensors]([&] {
        sensors::StepInputs in;
        in.vehicle = *v.state.newest;
        for (std::size_t j = 0; j < n; ++j) {
          if (j != i) in.others.push_back(*vehicles[j]->state.newest);
        }
        in.walkers = walkers;
        sensors::StepOutputs out = v.sensors->step(in, tick_of(kSensors, k, t, i));
        if (out.imu) v.imu.newest = out.imu;
        if (out.fix) v.fix.newest = out.fix;
        if (out.altimeter) v.altimeter.newest = out.altimeter;
        v.proximity.newest = out.proximity;
      });
    }
    for (std::size_t i = 0;
         i < n && (vehicles[i]->estimator || vehicles[i]->truth) && due(kEstimator); ++i) {
      VehicleLoop& v = *vehicles[i];
      meter[kEstimator]([&] {
        if (v.truth) {
          const VehicleSample& truth = *v.state.newest;
          v.estimate.newest =
              v.truth->step(truth, tick_of(kEstimator, truth.tick, truth.time_s, i));
          return;
        }
        estimator::StepInputs in;
        in.imu = need(v.imu.newest, "estimator", "sensors/imu", k);
        in.fix = v.fix.newest;
        if (s.sensors.altimeter_rate_hz > 0.0) in.altimeter = v.altimeter.newest;
        v.estimate.newest =
            v.estimator->step(in, tick_of(kEstimator, in.imu.tick, in.imu.time_s, i));
      });
    }
    for (std::size_t i = 0; i < n && vehicles[i]->target && due(kTarget); ++i) {
      VehicleLoop& v = *vehicles[i];
      meter[kTarget](
          [&] { v.person.newest = v.target->step({}, tick_of(kTarget, k, t, i)).state; });
    }
    for (std::size_t i = 0; i < n && vehicles[i]->detector && due(kDetector); ++i) {
      VehicleLoop& v = *vehicles[i];
      meter[kDetector]([&] {
        detector::StepInputs in;
        in.vehicle = *v.state.newest;
        in.target = need(v.person.newest, "detector", "target/state", k);
        in.walkers = walkers;
        v.detections.newest =
            v.detector->step(in, tick_of(kDetector, in.vehicle.tick, in.vehicle.time_s, i));
      });
    }
    for (std::size_t i = 0; i < n && vehicles[i]->tracker && due(kTracker); ++i) {
      VehicleLoop& v = *vehicles[i];
      meter[kTracker]([&] {
        tracker::StepInputs in;
        in.vehicle = v.flown();
        in.frames = need(v.detections.newest, "tracker", "sensors/detections", k);
        v.track.newest =
            v.tracker->step(in, tick_of(kTracker, in.vehicle.tick, in.vehicle.time_s, i));
      });
    }
    for (std::size_t i = 0; i < n && vehicles[i]->avoidance && due(kAvoidance); ++i) {
      VehicleLoop& v = *vehicles[i];
      meter[kAvoidance]([&] {
        avoidance::StepInputs in;
        in.vehicle = v.flown();
        in.target = v.person.before;
        in.beams = v.proximity.before;
        v.command.newest =
            v.avoidance->step(in, tick_of(kAvoidance, in.vehicle.tick, in.vehicle.time_s, i));
      });
    }
    for (std::size_t i = 0; i < n && due(kController); ++i) {
      VehicleLoop& v = *vehicles[i];
      meter[kController]([&] {
        controller::StepInputs in;
        in.vehicle = v.flown();
        if (v.tracker) {
          in.track = v.track.before;
        } else {
          in.target = v.person.before;
        }
        in.avoidance = v.command.before;
        v.motors.newest =
            v.controller->step(in, tick_of(kController, in.vehicle.tick, in.vehicle.time_s, i));
      });
    }
    // The first vehicle's distance, as metrics.json's top level has it: on the ticks with a
    // person's state of the same tick (a target of a slower rate skips the others).
    const VehicleLoop& first = *vehicles[0];
    if (first.person.newest && first.person.newest->tick == k && t >= s.run.settle_s) {
      distance_sum +=
          (first.state.newest->position_m.head<2>() - first.person.newest->position_m.head<2>())
              .norm();
      ++distance_n;
    }
    // Dynamics applies the thrusts of tick k on the controller's ticks (held between them) and
    // integrates every vehicle to k+1.
    meter[kDynamics]([&] {
      for (std::size_t i = 0; i < n && due(kController); ++i) {
        const controller::StepOutputs& m = *vehicles[i]->motors.newest;
        plant.command(i, m.control.thrust_n, m.tick);
      }
      plant.integrate(serial);
    });
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();

  RunResult r;
  for (int role = 0; role < kRoles; ++role) r.role_us[role] = meter[role].us_per_tick(ticks);
  r.total_us = wall_s * 1e6 / static_cast<double>(ticks);
  r.real_time_factor = static_cast<double>(ticks) * dt / wall_s;
  r.distance_mean_m = distance_n > 0 ? distance_sum / static_cast<double>(distance_n) : NAN;
  return r;
}

// The states as the recorder writes vehicle_state.csv: each tick's vehicles in the run's order,
// the vehicle_id column only in a run of several.
void write_vehicle_state(const Scenario& s, const std::vector<VehicleSample>& states,
                         const std::string& path) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  const bool keyed = s.vehicle_count() > 1;
  out << csv::vehicle_state_header(keyed) << "\n";
  for (std::size_t j = 0; j < states.size(); ++j) {
    const std::size_t i = j % s.vehicle_count();
    std::optional<std::uint32_t> id;
    if (keyed) id = s.vehicle_spec(i).id;
    out << csv::vehicle_state_row(states[j], id) << "\n";
  }
  out.close();
  if (!out) throw std::runtime_error(path + ": write failed");
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int run(int argc, char** argv) {
  std::string file, state_file;
  int runs = 3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return 0;
    }
    if (a == "--runs" && i + 1 < argc) {
      runs = std::atoi(argv[++i]);
      if (runs < 1) {
        std::cerr << "uav_floor: --runs needs a positive count, got " << argv[i] << "\n";
        return 2;
      }
    } else if (a == "--vehicle-state" && i + 1 < argc) {
      state_file = argv[++i];
    } else if (!a.empty() && a[0] != '-' && file.empty()) {
      file = a;
    } else {
      std::cerr << "uav_floor: unexpected argument " << a << "\n" << kUsage;
      return 2;
    }
  }
  if (file.empty()) {
    std::cerr << kUsage;
    return 2;
  }

  const Scenario s = Scenario::load(file);
  const Setup setup(s);
  std::vector<VehicleSample> states;
  std::vector<RunResult> results;
  for (int i = 0; i < runs; ++i) {
    results.push_back(run_once(setup, i == 0 && !state_file.empty() ? &states : nullptr));
  }
  if (!state_file.empty()) write_vehicle_state(s, states, state_file);
  const auto med = [&](auto field) {
    std::vector<double> v;
    for (const RunResult& r : results) v.push_back(field(r));
    return median(v);
  };

  std::printf("%s: %lld ticks at %g Hz, median of %d runs\n", s.run.name.c_str(),
              static_cast<long long>(s.run.ticks()), s.run.rate_hz, runs);
  for (int role = 0; role < kRoles; ++role) {
    const bool present =
        role == kDynamics || role == kController || s.services.has(kRoleNames[role]);
    if (!present) continue;
    std::printf("  %-10s %9.2f us/tick\n", kRoleNames[role],
                med([role](const RunResult& r) { return r.role_us[role]; }));
  }
  std::printf("  %-10s %9.2f us/tick\n", "total",
              med([](const RunResult& r) { return r.total_us; }));
  std::printf("  real-time factor %.0fx\n",
              med([](const RunResult& r) { return r.real_time_factor; }));
  std::printf("  distance mean after %g s: %.4f m\n", s.run.settle_s,
              med([](const RunResult& r) { return r.distance_mean_m; }));
  return 0;
}

}  // namespace
}  // namespace uav

int main(int argc, char** argv) {
  return uav::fatal::guarded_main("uav_floor", [&] { return uav::run(argc, argv); });
}
