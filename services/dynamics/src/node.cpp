// uav_dynamics: the lockstep master and the only source of ground truth. Simbody integrates the
// quadrotor's rigid body under the four rotor thrusts.
#include <chrono>
#include <cstdlib>
#include <iostream>
#include <map>
#include <optional>
#include <thread>

#include "dynamics/parallel.hpp"
#include "dynamics/step.hpp"
#include "uav/convert.hpp"
#include "uav/service.hpp"
#include "uav/topic_table.hpp"
#include "uav/world_inbox.hpp"

namespace uav::dynamics {
namespace {

const char* kAbout =
    "uav_dynamics: Simbody integrates the quadrotor's rigid body; the lockstep master.\n"
    "lockstep: waits for every service's answer to tick k before integrating to k+1; a\n"
    "service silent for run.step_timeout_s fails the run, naming it.\n"
    "realtime: steps on the wall clock with the latest command; the motors hold it for\n"
    "vehicle.motor_timeout_s, then stop until a new one comes (an ESC re-arming).\n"
    "The ground is the plane z = 0; a ground contact faster than vehicle.crash_speed_mps\n"
    "or any obstacle, walker or other vehicle contact is a crash, told on sim/events.\n"
    "It integrates every vehicle of the run (the scenario's vehicles:), each its own body,\n"
    "on one thread per core (UAV_DYNAMICS_THREADS=N: N threads); the same bits on any count.\n"
    "Wind (the wind: section): a mean plus Dryden gusts, seeded, applied through the drag and\n"
    "published on world/wind each tick. The obstacles and walkers it tells contacts with are\n"
    "the world role's (world/octomap before tick 0, world/walkers of each tick).\n";

using Clock = std::chrono::steady_clock;

std::vector<std::uint32_t> vehicle_ids(const Scenario& s) {
  std::vector<std::uint32_t> ids;
  for (std::size_t i = 0; i < s.vehicle_count(); ++i) ids.push_back(s.vehicle_spec(i).id);
  return ids;
}

class DynamicsService final : public service::Service {
  // What realtime keeps of a vehicle beyond the step's: when its last command came.
  struct Command {
    Clock::time_point last = Clock::now();
    bool have = false;
    std::int64_t tick = -1;  // of the newest command taken
  };

 public:
  explicit DynamicsService(const ServiceOptions& o)
      : Service("dynamics", o, service::Kind::kMaster),
        s_(scenario()),
        step_(s_),
        commands_(step_.vehicle_count()),
        ids_(vehicle_ids(s_)) {
    jobs_.emplace(ParallelJobs::count_for(ids_.size(), threads_wanted()));
  }

 private:
  // The world role's map, before readiness: the contacts are told against it.
  void on_open() override {
    if (!s_.services.has("world")) return;
    if (!wait_latched([this] { return world_.has(); }, "world/octomap", "world")) return;
    step_.set_map(*world_.take());
  }
  // UAV_DYNAMICS_THREADS: the threads that integrate the vehicles (0 or unset: one per core).
  static std::size_t threads_wanted() {
    const char* v = std::getenv("UAV_DYNAMICS_THREADS");
    if (v == nullptr || *v == '\0') return 0;
    char* end = nullptr;
    const long n = std::strtol(v, &end, 10);
    if (*end != '\0' || n < 0 || n > 1024) {
      throw std::invalid_argument(std::string("UAV_DYNAMICS_THREADS=") + v +
                                  ": expected a thread count from 0 (one per core) to 1024");
    }
    return static_cast<std::size_t>(n);
  }
  int loop() override {
    // Readiness: every other service of the run (and every observer) answers -1.
    for (const auto& name : run_services()) {
      if (name != role()) ready_roles_.push_back(name);
      const table::RoleRow* r = table::role(name);
      if (r != nullptr && r->answers_ticks) tick_roles_.push_back(name);
      periods_[name] = period_of(name);
      answer_topic_[name] = answer_topic_of(name);
    }
    // Multi-rate: a tick waits only for the services due on it, and for a motor command only on
    // the controller's ticks (between them the last one is held, as an ESC holds it).
    const std::int64_t motor_period = period_of("controller");
    if (!wait_answers(-1, s_.run.ready_timeout_s, ready_roles_)) {
      if (stopping()) return 130;
      return fail(-1, "services not ready: " + missing(-1, ready_roles_));
    }

    const bool lockstep = s_.run.mode == TimeMode::kLockstep;
    const double dt = s_.run.dt();
    const std::int64_t ticks = s_.run.ticks();
    event(0, "start",
          std::string(lockstep ? "lockstep" : "realtime") + " run of " + std::to_string(ticks) +
              " ticks");
    wall_start_ = Clock::now();
    for (Command& c : commands_) c.last = Clock::now();
    for (std::int64_t k = 0; k < ticks; ++k) {
      if (stopping()) {
        event(k, "end", "stopped by signal");
        publish_end(k, "stopped by signal");
        return 130;
      }
      const auto tick_start = Clock::now();
      auto wait_start = tick_start;
      double waited_s = 0.0;
      const std::vector<VehicleSample> states = publish(k);
      if (lockstep) {
        std::vector<std::optional<msg::MotorCommand>> commands(ids_.size());
        const bool motors_due = k % motor_period == 0;
        wait_start = Clock::now();
        const auto commanded = [&] {
          bool all = true;
          for (std::size_t i = 0; i < ids_.size(); ++i) {
            if (!commands[i]) commands[i] = motors_.reader().take_tick(k, ids_[i]);
            all = all && commands[i].has_value();
          }
          return all;
        };
        const bool answered =
            wait([&] { return (!motors_due || commanded()) && all_answered(k, tick_roles_); },
                 s_.run.step_timeout_s);
        waited_s = std::chrono::duration<double>(Clock::now() - wait_start).count();
        timing().wait_s += waited_s;
        if (!answered) {
          if (stopping()) continue;  // handled at the top of the loop
          std::string late = missing(k, tick_roles_);
          for (std::size_t i = 0; i < ids_.size() && motors_due; ++i) {
            if (commands[i]) continue;
            late += (late.empty() ? "" : ", ") + who("controller") + " on control/motors" +
                    of_vehicle(ids_[i]);
          }
          return fail(k, "tick " + std::to_string(k) + " not answered within " +
                             format_number(s_.run.step_timeout_s) + " s by: " + late);
        }
        for (std::size_t i = 0; i < ids_.size(); ++i) {
          if (commands[i]) apply(i, *commands[i]);
        }
        contacts(k, states);  // the world has answered k: its walkers of k are in
      } else {
        contacts(k, states);  // the newest walkers at or before k
        for (std::size_t i = 0; i < ids_.size(); ++i) {
          Command& c = commands_[i];
          RigidBody& body = step_.body(i);
          if (auto command = motors_.reader().latest(ids_[i])) {
            if (command->tick() != c.tick) {
              const double silent_s = std::chrono::duration<double>(Clock::now() - c.last).count();
              c.last = Clock::now();
              c.have = true;
              // A new command after the cut: the ESCs re-arm (not after a crash: that flight
              // is over).
              if (body.state().motors_cut && !step_.wrecked(i)) {
                body.arm_motors();
                event(k, "motors_armed",
                      "control/motors back after " + format_number(silent_s) + " s", ids_[i]);
              }
              apply(i, *command);
            }
          }
          const double silent_s = std::chrono::duration<double>(Clock::now() - c.last).count();
          if (c.have && !body.state().motors_cut && silent_s > s_.vehicle.motor_timeout_s) {
            body.cut_motors();
            event(k, "motors_cut", "no control/motors for " + format_number(silent_s) + " s",
                  ids_[i]);
          }
        }
      }
      // The vehicles' bodies are independent systems: integrated side by side, same result.
      step_.integrate([this](std::size_t n, const std::function<void(std::size_t)>& job) {
        jobs_->run(n, job);
      });
      // The master's step: publishing the tick and integrating it, waiting excluded.
      timing().step_s +=
          std::chrono::duration<double>(Clock::now() - tick_start).count() - waited_s;
      ++timing().steps;
      if (!lockstep) {
        std::this_thread::sleep_until(wall_start_ +
                                      std::chrono::duration_cast<Clock::duration>(
                                          std::chrono::duration<double>((k + 1) * dt)));
      }
    }
    event(ticks, "end", "completed " + std::to_string(ticks) + " ticks");
    publish_end(ticks, "completed");
    return 0;
  }

 private:
  // The contacts begun by the step to tick k (k > 0), against the world's walkers of tick k (in
  // realtime the newest before it, if k's has not come), written on sim/events.
  void contacts(std::int64_t k, const std::vector<VehicleSample>& states) {
    std::vector<WalkerSample> walkers;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      auto it = walkers_.upper_bound(k);
      if (it != walkers_.begin()) {
        --it;
        walkers = it->second;
        walkers_.erase(walkers_.begin(), it);  // the older ticks are done with
      }
    }
    if (k == 0) return;
    for (const ContactEvent& e : step_.contacts(k, states, walkers)) {
      msg::SimEvent m = to_msg(e);
      events_.write(m);
    }
  }
  // world/walkers: the world role's answer of a tick, for every vehicle at once (a world topic
  // has one sample a tick), and the walkers the contacts of that tick are told against.
  void on_walkers(const msg::WalkerStates& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& by_vehicle = answered_by_topic_[Topic<msg::WalkerStates>::kName];
    for (const std::uint32_t id : ids_) note_answer(by_vehicle, id, m.tick());
    walkers_[m.tick()] = from_msg(m).walkers;
  }
  // From each role's ack topic; the skeleton's readers pass only acks that name their topic's
  // role, so a role answers only as itself.
  void on_ack(const msg::LockstepAck& a) {
    std::lock_guard<std::mutex> lock(mutex_);
    note_answer(answered_[a.service().to_string()], a.vehicle_id(), a.tick());
  }
  // Keeps the newest tick each vehicle answered.
  static void note_answer(std::map<std::uint32_t, std::int64_t>& by_vehicle, std::uint32_t vehicle,
                          std::int64_t tick) {
    std::int64_t& t = by_vehicle.try_emplace(vehicle, tick).first->second;
    t = std::max(t, tick);
  }
  // Whether every vehicle's newest answer in `by_vehicle` is at least `tick`; readiness (tick < 0)
  // is answered once for all.
  bool every_vehicle(const std::map<std::uint32_t, std::int64_t>& by_vehicle,
                     std::int64_t tick) const {
    if (tick < 0) {
      for (const auto& [id, t] : by_vehicle) {
        (void)id;
        if (t >= tick) return true;
      }
      return false;
    }
    for (const std::uint32_t id : ids_) {
      const auto it = by_vehicle.find(id);
      if (it == by_vehicle.end() || it->second < tick) return false;
    }
    return true;
  }
  // The tick `role` must have answered for tick k to go on: its last due tick (k < 0: k).
  std::int64_t due(const std::string& role, std::int64_t k) const {
    const auto it = periods_.find(role);
    const std::int64_t p = it == periods_.end() ? 1 : it->second;
    return k < 0 ? k : (k / p) * p;
  }
  // Whether `role` answered tick k: by its answer output tagged k (control/motors is waited for
  // on its own), else on its ack topic; readiness (k = -1) is always on its ack topic.
  bool answered(const std::string& role, std::int64_t k) const {
    const auto a = answer_topic_.find(role);
    if (k >= 0 && a != answer_topic_.end() && !a->second.empty()) {
      if (a->second == "control/motors") return true;
      const auto it = answered_by_topic_.find(a->second);
      return it != answered_by_topic_.end() && every_vehicle(it->second, due(role, k));
    }
    const auto it = answered_.find(role);
    return it != answered_.end() && every_vehicle(it->second, due(role, k));
  }
  bool all_answered(std::int64_t k, const std::vector<std::string>& roles) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& r : roles) {
      if (!answered(r, k)) return false;
    }
    return true;
  }
  template <typename Msg>
  service::Input<Msg>& answers() {
    return input<Msg>(
        [this](const Msg& m) {
          std::lock_guard<std::mutex> lock(mutex_);
          note_answer(answered_by_topic_[Topic<Msg>::kName], m.vehicle_id(), m.tick());
        },
        "answers of the ticks");
  }
  std::string missing(std::int64_t k, const std::vector<std::string>& roles) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string out;
    for (const auto& r : roles) {
      if (!answered(r, k)) {
        out += (out.empty() ? "" : ", ") + who(r);
      }
    }
    return out;
  }
  bool wait_answers(std::int64_t k, double timeout_s, const std::vector<std::string>& roles) {
    return wait([&] { return all_answered(k, roles); }, timeout_s);
  }

  void apply(std::size_t vehicle, const msg::MotorCommand& m) {
    step_.command(vehicle, m.thrust_n(), m.tick());
    commands_[vehicle].tick = m.tick();
  }
  // " of vehicle ID" in a run of several, else "".
  std::string of_vehicle(std::uint32_t id) const {
    return ids_.size() > 1 ? " of vehicle " + std::to_string(id) : std::string();
  }

  // Publishes tick k on vehicle/state, world/wind and, last, sim/clock; returns the states.
  std::vector<VehicleSample> publish(std::int64_t k) {
    StepOutputs out = step_.publish(k);
    for (std::size_t i = 0; i < out.states.size(); ++i) {
      msg::VehicleState m = to_msg(out.states[i], ids_[i]);
      state_.write(m);
    }
    if (out.wind) {
      msg::WindState ws;
      ws.vehicle_id(s_.run.vehicle_id);
      ws.tick(out.wind->tick);
      ws.time_s(out.wind->time_s);
      ws.velocity_mps(to_array(out.wind->velocity_mps));
      ws.mean_mps(to_array(out.wind->mean_mps));
      wind_out_.write(ws);
    }
    write_clock(k, false);
    return std::move(out.states);
  }

  // sim/clock of tick k (end: the end marker). Tick N = ticks is only the end marker: no service
  // answers it and no vehicle/state goes with it, so the recording of every topic ends at tick
  // N-1 whatever the timing.
  void write_clock(std::int64_t k, bool end) {
    msg::SimClock c;
    c.vehicle_id(s_.run.vehicle_id);
    c.tick(k);
    c.time_s(static_cast<double>(k) * s_.run.dt());
    c.dt_s(s_.run.dt());
    c.lockstep(s_.run.mode == TimeMode::kLockstep);
    c.end_of_run(end);
    clock_.write(c);
  }

  // The end marker; the skeleton then flushes every writer and says done.
  void publish_end(std::int64_t k, const std::string& reason) {
    write_clock(k, true);
    msg::SimEnd e;
    e.vehicle_id(s_.run.vehicle_id);
    e.tick(k);
    e.time_s(static_cast<double>(k) * s_.run.dt());
    e.reason(reason.substr(0, 128));
    end_.write(e);
  }

  // An event of vehicle `id` (0: of the run, told with the first vehicle's id).
  void event(std::int64_t k, const std::string& kind, const std::string& text,
             std::uint32_t id = 0) {
    msg::SimEvent e;
    e.vehicle_id(id == 0 ? s_.run.vehicle_id : id);
    e.tick(k);
    e.time_s(static_cast<double>(k) * s_.run.dt());
    e.kind(kind);
    e.text(text.substr(0, 255));
    e.hit_index(-1);  // no contact: hit empty, nothing hit
    events_.write(e);
  }

  int fail(std::int64_t k, const std::string& why) {
    std::cerr << "uav_dynamics: error: " << why << std::endl;
    event(std::max<std::int64_t>(k, 0), "fault", why);
    publish_end(std::max<std::int64_t>(k, 0), why);
    return 1;
  }

  const Scenario& s_;
  std::mutex mutex_;
  // Per role, the newest tick each vehicle answered on its ack topic.
  std::map<std::string, std::map<std::uint32_t, std::int64_t>> answered_;
  Step step_;                         // the bodies, the wind and the contacts
  std::vector<Command> commands_;     // per vehicle
  std::vector<std::uint32_t> ids_;    // the vehicles' ids, in the run's order
  std::optional<ParallelJobs> jobs_;  // integrates the vehicles of a tick, one thread per core
  service::Output<msg::SimClock>& clock_ = output<msg::SimClock>("each tick; end_of_run last");
  service::Output<msg::VehicleState>& state_ = output<msg::VehicleState>("each tick");
  service::Output<msg::SimEvent>& events_ =
      output<msg::SimEvent>("start, end, motors cut/armed, touchdowns, crashes, faults");
  service::Output<msg::SimEnd>& end_ = output<msg::SimEnd>("latched, once at the end");
  service::Output<msg::WindState>& wind_out_ =
      output<msg::WindState>("each tick of a run with wind");
  service::Input<msg::MotorCommand>& motors_ = input<msg::MotorCommand>(
      service::Tick::kCurrent, service::Need::kRequired, "the rotor thrusts for tick k");
  service::AckInputs& acks_ =
      acks([this](const msg::LockstepAck& a) { on_ack(a); }, "every service's answers");
  std::vector<std::string> ready_roles_, tick_roles_;
  std::map<std::string, std::int64_t> periods_;      // period in ticks of each role (hellos)
  std::map<std::string, std::string> answer_topic_;  // of each role ("": on its ack topic)
  // Per answer topic, the newest tick seen of each vehicle.
  std::map<std::string, std::map<std::uint32_t, std::int64_t>> answered_by_topic_;
  service::Input<msg::Proximity>& proximity_answers_ = answers<msg::Proximity>();
  service::Input<msg::TargetState>& target_answers_ = answers<msg::TargetState>();
  service::Input<msg::AvoidanceCommand>& avoidance_answers_ = answers<msg::AvoidanceCommand>();
  service::Input<msg::VehicleEstimate>& estimate_answers_ = answers<msg::VehicleEstimate>();
  service::Input<msg::TargetDetections>& detector_answers_ = answers<msg::TargetDetections>();
  service::Input<msg::TargetTrack>& tracker_answers_ = answers<msg::TargetTrack>();
  service::Input<msg::WalkerStates>& walkers_in_ =
      input<msg::WalkerStates>([this](const msg::WalkerStates& m) { on_walkers(m); },
                               "the world's answers: the walkers of each tick, for the contacts");
  std::map<std::int64_t, std::vector<WalkerSample>> walkers_;  // by tick, not yet told against
  WorldInbox world_;
  service::Input<msg::OctomapMsg>& map_in_ = input<msg::OctomapMsg>(
      [this](const msg::OctomapMsg& m) { world_.put(m); }, "latched: the map, before tick 0");
  Clock::time_point wall_start_ = Clock::now();
};

}  // namespace
}  // namespace uav::dynamics

namespace uav::dynamics {
service::Factory factory() { return service::factory_of<DynamicsService>("uav_dynamics", kAbout); }
}  // namespace uav::dynamics
