// uav_floor: the compute floor of a run. The logic libraries of every ticking service, driven by
// the lockstep data flow of docs/ARCHITECTURE.md in one thread of one process, without DDS: at
// tick k sensors, avoidance and the controller see vehicle state k and the target walks to time
// k dt, while avoidance and the controller use the target and avoidance outputs (and avoidance
// the beams) of tick k-1; dynamics then applies the controller's thrusts of tick k and integrates
// to k+1. What a run costs beyond this is transport and waiting.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "avoidance/vortex_field.hpp"
#include "controller/follow_controller.hpp"
#include "dynamics/rigid_body.hpp"
#include "sensors/proximity.hpp"
#include "target/planner.hpp"
#include "target/scripted.hpp"
#include "uav/fatal.hpp"
#include "uav/scenario.hpp"
#include "uav/walkers.hpp"
#include "uav/world.hpp"

namespace uav {
namespace {

const char* kUsage =
    "usage: uav_floor SCENARIO_FILE [--runs N]\n"
    "Runs the logic of every service of the scenario (dynamics, sensors, target, avoidance,\n"
    "controller) in the lockstep data flow of one run, in one process without DDS, and prints\n"
    "the microseconds per tick of each service, the total, the real-time factor (simulated /\n"
    "wall time) and the distance mean after run.settle_s; medians over N runs (default 3).\n"
    "Every vehicle of the run (vehicles:) is stepped; the distance is the first vehicle's.\n"
    "Setup (map, path planning) is not timed.\n";

using Clock = std::chrono::steady_clock;

// Accumulates the wall time of one service's calls.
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

struct RunResult {
  double dynamics_us = 0, sensors_us = 0, target_us = 0, avoidance_us = 0, controller_us = 0;
  double total_us = 0;  // per tick, the whole loop
  double real_time_factor = 0;
  double distance_mean_m = 0;
};

// A person: scripted or planned, as the scenario's target role would walk it.
class Walker {
 public:
  Walker(const TargetConfig& c, double duration_s, const octomap::OcTree& map) {
    if (c.kind == TargetKind::kPlanner) {
      const target::PlannedPath path = target::plan_path(map, c);
      planned_.emplace(path.smoothed, c.speed_mps, c.start_delay_s);
    } else {
      scripted_.emplace(c, c.speed_mps * duration_s + 10.0);
    }
  }
  TargetSample at(double time_s) const {
    return planned_ ? planned_->at(time_s) : scripted_->at(time_s);
  }

 private:
  std::optional<target::PathWalker> planned_;
  std::optional<target::ScriptedTarget> scripted_;
};

// Every person of the run, in order (Scenario::person).
std::vector<Walker> walkers_of(const Scenario& s, const octomap::OcTree& map) {
  std::vector<Walker> out;
  for (std::size_t p = 0; p < s.people_count(); ++p) {
    out.emplace_back(s.person(p), s.run.duration_s, map);
  }
  return out;
}

// One vehicle's logic, as the services keep it per vehicle, and the outputs of its tick k-1, read
// at tick k.
struct VehicleLoop {
  VehicleLoop(const Scenario& s, const octomap::OcTree& map, std::size_t i)
      : body(s.vehicle_of(i)),
        sensors(map, s.sensors_of(i)),
        field(s.avoidance, s.controller_of(i)),
        controller(s.controller_of(i), s.vehicle_of(i)),
        person(s.vehicle_spec(i).person) {}
  dynamics::RigidBody body;
  sensors::ProximitySensors sensors;
  avoidance::VortexField field;
  controller::FollowController controller;
  std::size_t person;
  VehicleSample vehicle;
  std::optional<TargetSample> target_prev, target_now;
  std::optional<AvoidanceSample> avoidance_prev, avoidance_now;
  std::optional<std::array<sensors::BeamReading, kBeamCount>> beams_prev, beams_now;
  double beams_prev_time_s = 0.0;
};

RunResult run_once(const Scenario& s, const octomap::OcTree& map,
                   const std::vector<Walker>& walkers) {
  const bool has_sensors = s.services.has("sensors");
  const bool has_target = s.services.has("target");
  const bool has_avoidance = s.services.has("avoidance");
  const double dt = s.run.dt();
  const std::int64_t ticks = s.run.ticks();

  std::vector<std::unique_ptr<VehicleLoop>> vehicles;
  for (std::size_t i = 0; i < s.vehicle_count(); ++i) {
    vehicles.push_back(std::make_unique<VehicleLoop>(s, map, i));
  }

  Meter m_dynamics, m_sensors, m_target, m_avoidance, m_controller;
  double distance_sum = 0.0;
  std::int64_t distance_n = 0;
  const auto start = Clock::now();
  for (std::int64_t k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * dt;
    // Dynamics publishes the state of tick k of every vehicle, stamped with the clock's time.
    for (auto& v : vehicles) {
      v->vehicle = m_dynamics([&] { return v->body.state(); });
      v->vehicle.tick = k;
      v->vehicle.time_s = t;
    }
    for (std::size_t i = 0; i < vehicles.size(); ++i) {
      VehicleLoop& v = *vehicles[i];
      v.target_now.reset();
      if (has_target) {
        v.target_now = m_target([&] {
          TargetSample p = walkers[v.person].at(t);
          p.tick = k;
          p.time_s = t;
          return p;
        });
      }
      v.beams_now.reset();
      if (has_sensors) {
        v.beams_now = m_sensors([&] {
          // The other vehicles of the tick, met by the beams as the sensors service meets them.
          std::vector<MovingSphere> others;
          for (std::size_t j = 0; j < vehicles.size(); ++j) {
            if (j == i) continue;
            others.push_back(sphere_of(vehicles[j]->vehicle, s.vehicle.radius_m));
          }
          return v.sensors.cast(v.vehicle, others);
        });
      }
      v.avoidance_now.reset();
      if (has_avoidance) {
        v.avoidance_now = m_avoidance([&] {
          avoidance::Input in;
          in.vehicle = v.vehicle;
          in.has_target = v.target_prev.has_value();
          if (in.has_target) in.target = *v.target_prev;
          if (v.beams_prev) {
            for (const auto& b : *v.beams_prev) {
              if (b.hit) in.hits_m.emplace_back(b.hit_point_m.x(), b.hit_point_m.y());
            }
          }
          AvoidanceSample out = v.field.step(in, dt);
          out.tick = k;
          out.time_s = t;
          out.sensing_ok = !has_sensors || (v.beams_prev && t - v.beams_prev_time_s <=
                                                                s.controller.sensing_timeout_s);
          return out;
        });
      }
      const controller::Output command = m_controller([&] {
        controller::Input in;
        in.vehicle = v.vehicle;
        in.has_target = v.target_prev.has_value();
        if (in.has_target) in.target = *v.target_prev;
        in.avoidance_expected = has_avoidance;
        in.has_avoidance = v.avoidance_prev.has_value();
        if (in.has_avoidance) in.avoidance = *v.avoidance_prev;
        return v.controller.step(in, dt);
      });
      v.body.set_motor_thrusts(command.thrust_n);
    }
    for (std::size_t i = 0; i < vehicles.size(); ++i) {
      VehicleLoop& v = *vehicles[i];
      m_dynamics([&] { v.body.step(dt); });
      // The first vehicle's distance, as metrics.json's top level has it.
      if (i == 0 && v.target_now && t >= s.run.settle_s) {
        distance_sum +=
            (v.vehicle.position_m.head<2>() - v.target_now->position_m.head<2>()).norm();
        ++distance_n;
      }
      v.target_prev = v.target_now;
      v.avoidance_prev = v.avoidance_now;
      if (v.beams_now) {
        v.beams_prev = v.beams_now;
        v.beams_prev_time_s = t;
      }
    }
  }
  const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();

  RunResult r;
  r.dynamics_us = m_dynamics.us_per_tick(ticks);
  r.sensors_us = m_sensors.us_per_tick(ticks);
  r.target_us = m_target.us_per_tick(ticks);
  r.avoidance_us = m_avoidance.us_per_tick(ticks);
  r.controller_us = m_controller.us_per_tick(ticks);
  r.total_us = wall_s * 1e6 / static_cast<double>(ticks);
  r.real_time_factor = static_cast<double>(ticks) * dt / wall_s;
  r.distance_mean_m = distance_n > 0 ? distance_sum / static_cast<double>(distance_n) : NAN;
  return r;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int run(int argc, char** argv) {
  std::string file;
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
  // The map the sensors cast over and the planner plans in (an empty tree for an empty world,
  // as the planner service uses).
  std::unique_ptr<octomap::OcTree> map =
      s.world.empty() ? std::make_unique<octomap::OcTree>(s.world.resolution_m)
                      : world::build_map(s.world);
  const std::vector<Walker> walkers = walkers_of(s, *map);

  std::vector<RunResult> results;
  for (int i = 0; i < runs; ++i) results.push_back(run_once(s, *map, walkers));
  auto med = [&](double RunResult::*field) {
    std::vector<double> v;
    for (const RunResult& r : results) v.push_back(r.*field);
    return median(v);
  };

  std::printf("%s: %lld ticks at %g Hz, median of %d runs\n", s.run.name.c_str(),
              static_cast<long long>(s.run.ticks()), s.run.rate_hz, runs);
  const struct {
    const char* role;
    double RunResult::*field;
    bool present;
  } rows[] = {
      {"dynamics", &RunResult::dynamics_us, true},
      {"sensors", &RunResult::sensors_us, s.services.has("sensors")},
      {"target", &RunResult::target_us, s.services.has("target")},
      {"avoidance", &RunResult::avoidance_us, s.services.has("avoidance")},
      {"controller", &RunResult::controller_us, true},
  };
  for (const auto& row : rows) {
    if (row.present) std::printf("  %-10s %9.2f us/tick\n", row.role, med(row.field));
  }
  std::printf("  %-10s %9.2f us/tick\n", "total", med(&RunResult::total_us));
  std::printf("  real-time factor %.0fx\n", med(&RunResult::real_time_factor));
  std::printf("  distance mean after %g s: %.4f m\n", s.run.settle_s,
              med(&RunResult::distance_mean_m));
  return 0;
}

}  // namespace
}  // namespace uav

int main(int argc, char** argv) {
  return uav::fatal::guarded_main("uav_floor", [&] { return uav::run(argc, argv); });
}
