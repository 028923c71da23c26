// The service skeleton: a service is a class that declares its ports and a step function; the
// skeleton does the rest, the same way for every service (docs/ARCHITECTURE.md):
//  - ports: each input names its topic (by message type), which sample a tick uses (this tick,
//    the previous tick, the newest, or every sample to a callback) and whether it is required;
//    each output names its topic. QoS comes from the topic table (uav/topic_table.hpp) per time
//    mode. --help, --ports (read by the docs' topic table) and sim/hello list the same ports.
//  - life: create the DDS entities, announce the ports on sim/hello, wait for the hellos of every
//    role of the run (and run.observers observers), check their type hashes, wait until every
//    endpoint matched as many peers as the hellos announce (readiness), answer tick -1, run the
//    ticks, and at the end flush every writer and announce done with the sample counts.
//  - ticks: lockstep: tick k runs when every kCurrent input has its sample of tick k and every
//    required kPrevious input its sample of k-1, then the service answers k (by its answer
//    output, or on its own ack topic sim/ack/ROLE, the only one its permissions let it write).
//    Realtime: a tick runs on each new kCurrent sample, with the newest sample of every other
//    input.
// No process-wide state: each service owns its participant and waker, so several services can
// live in one process.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "uav/cli.hpp"
#include "uav/convert.hpp"
#include "uav/dds.hpp"
#include "uav/topic_table.hpp"

namespace uav::service {

// Which sample of an input a tick uses.
enum class Tick {
  kCurrent,   // the sample of this tick (lockstep waits for it; realtime: each new one is a tick)
  kPrevious,  // the sample of the previous tick (one tick of latency; none at tick 0)
  kNewest,    // the newest sample, never waited for (latched data, end-of-run marker)
  kEvery,     // every sample, handed to a callback as it arrives (recorder, viewer, acks)
};
enum class Need {
  kRequired,  // the run must have a writer of it
  kOptional,  // absent when no service of the run writes it
};

// How a service's readers get their QoS.
enum class ReaderQos { kData, kRecord, kView };

// How a service takes part in a run.
enum class Kind {
  kTicking,   // answers readiness and every tick (sensors, target, avoidance, controller)
  kMaster,    // publishes the ticks and waits for the answers (dynamics)
  kListener,  // answers readiness only (recorder)
  kPassive,   // announces nothing and waits for nobody: a viewer
};

// A declared port, as --help, --ports and sim/hello show it.
struct Port {
  std::string topic;
  std::string type;
  std::string hash;  // the type's IDL hash (idl/type_hashes.py)
  bool writes = false;
  bool answers = false;  // an output whose sample tagged k is the service's answer to tick k
  Tick tick = Tick::kNewest;
  Need need = Need::kRequired;
  std::string note;
  // An input of a topic written more sparsely than its writer steps (a 20 Hz position fix from
  // 200 Hz sensors): its samples are tagged with the multiples of this many ticks, which the
  // scenario fixes for every service alike; 0: every step of its writer.
  std::uint32_t period_ticks = 0;
};

// The tick a step runs for (uav/types.hpp: the roles' step functions take it too).
using TickInfo = uav::TickInfo;

// Where a service's wall time went, over the ticks it stepped.
struct Timing {
  std::uint64_t steps = 0;
  double step_s = 0.0;  // [s] in step()
  double wait_s = 0.0;  // [s] waiting for the inputs of a tick (or, for the master, the answers)
};

// What a service learnt of another from its sim/hello.
struct Peer {
  std::string service;
  std::string executable;
  std::vector<Port> ports;
  bool done = false;
  std::uint32_t period_ticks = 1;  // it steps at the multiples of this tick count
  Timing timing;                   // from the done hello
};

// One incarnation of a service: the participant that said its hello (dds::Origin). A service
// restarted in a run is a second incarnation of its role, with counts of its own; one that died
// never says done, so its counts stay unknown.
struct Incarnation {
  std::string service;
  std::string executable;
  int number = 1;     // 1, 2, ... per service, in the order their first hellos arrived
  bool done = false;  // it said done: the counts below are final
  std::map<std::string, std::uint64_t> written;     // samples written per topic
  std::map<std::string, std::uint64_t> superseded;  // per topic read: samples never taken
};

class Service;

namespace detail {

class PortBase {
 public:
  explicit PortBase(Port port) : port_(std::move(port)) {}
  virtual ~PortBase() = default;
  PortBase(const PortBase&) = delete;
  PortBase& operator=(const PortBase&) = delete;
  const Port& port() const { return port_; }
  // See Port::period_ticks; declared with the port, before the service runs.
  void set_period_ticks(std::uint32_t p) { port_.period_ticks = p; }
  virtual void open(dds::Participant& participant, const std::string& profile) = 0;
  virtual void close() = 0;
  virtual int matched() const = 0;
  // The run's vehicles (their ids, in order) and where the service keeps the index of the one it
  // steps: a port of a per-vehicle topic (table::per_vehicle) keeps a sample per vehicle. Set
  // before open().
  void bind_vehicles(const std::vector<std::uint32_t>& ids, const std::size_t* current) {
    ids_ = ids;
    current_ = current;
    per_vehicle_ = table::per_vehicle(port_.topic);
  }

 protected:
  bool per_vehicle() const { return per_vehicle_; }
  // How many samples a tick holds: one per vehicle, or one (a world topic).
  std::size_t slots() const { return per_vehicle_ ? std::max<std::size_t>(1, ids_.size()) : 1; }
  // The slot of the vehicle being stepped.
  std::size_t slot() const { return per_vehicle_ && current_ != nullptr ? *current_ : 0; }
  // The vehicle_id of slot i (a world topic: any, 0).
  std::uint32_t id_of(std::size_t i) const { return per_vehicle_ && i < ids_.size() ? ids_[i] : 0; }

 private:
  Port port_;
  std::vector<std::uint32_t> ids_;
  const std::size_t* current_ = nullptr;
  bool per_vehicle_ = false;
};

class InputBase : public PortBase {
 public:
  using PortBase::PortBase;
  // Lockstep: takes this input's sample of tick `want` (kCurrent, kPrevious; none when `want` is
  // negative), or its newest (kNewest). True when the sample the tick needs is there.
  virtual bool gather(std::int64_t want) = 0;
  // Realtime: a trigger takes its newest new sample (false when there is none); any other input
  // keeps its newest.
  virtual bool gather_realtime(bool trigger) = 0;
  // Tick and time of the sample held (kCurrent inputs stamp the step).
  virtual std::optional<TickInfo> stamp() const = 0;
  // Whether the sample of vehicle slot i is held (realtime: a vehicle without one is not stepped).
  virtual bool holds(std::size_t i) const = 0;
  // Samples this input never took because a newer one replaced them first (dds::Reader).
  virtual std::uint64_t superseded() const = 0;
};

class OutputBase : public PortBase {
 public:
  using PortBase::PortBase;
  virtual bool flush(double timeout_s) = 0;
  virtual std::uint64_t written() const = 0;
};

}  // namespace detail

// An input port: the sample of the current tick per its timing (get()), or every sample to a
// callback (Tick::kEvery).
template <typename Msg>
class Input final : public detail::InputBase {
  template <typename T, typename = void>
  struct HasTick : std::false_type {};
  template <typename T>
  struct HasTick<T, std::void_t<decltype(std::declval<const T&>().tick())>> : std::true_type {};
  static constexpr bool kTicked = HasTick<Msg>::value;
  template <typename T, typename = void>
  struct HasTime : std::false_type {};
  template <typename T>
  struct HasTime<T, std::void_t<decltype(std::declval<const T&>().time_s())>> : std::true_type {};

 public:
  using Callback = std::function<void(const Msg&)>;
  Input(Port port, Callback callback, std::function<void(const Msg&)> watch)
      : InputBase(std::move(port)), callback_(std::move(callback)), watch_(std::move(watch)) {}

  // The sample this tick uses for the vehicle being stepped, or nullptr (none yet, tick 0 of a
  // kPrevious input, or absent).
  const Msg* get() const { return at(slot()); }
  const Msg* operator->() const { return get(); }
  const Msg& operator*() const { return *get(); }
  explicit operator bool() const { return get() != nullptr; }
  // The sample of vehicle i this tick (a world topic: the one sample), or nullptr: what a service
  // that sees every vehicle reads of the others (the beams meet them).
  const Msg* of(std::size_t i) const { return per_vehicle() ? at(i) : at(0); }
  // The reader itself, for services with their own loop (dynamics, the target's planner).
  dds::Reader<Msg>& reader() { return *reader_; }

  void open(dds::Participant& participant, const std::string& profile) override {
    typename dds::Reader<Msg>::Filter filter = [this](const Msg& m) {
      if (watch_) watch_(m);
      if constexpr (std::is_same_v<Msg, msg::SimClock>) {
        // The end marker is never a tick to step (a callback still gets it, to record it).
        return callback_ || !m.end_of_run();
      }
      return true;
    };
    values_.assign(slots(), std::nullopt);
    // A tick needs every vehicle's sample: wake the loop on the last vehicle's (writers write a
    // tick's samples in vehicle order) and on any of a tick the last vehicle's already reached
    // (a writer of another order), not on each: a run of ten vehicles would wake each service
    // ten times a topic and tick for one step.
    typename dds::Reader<Msg>::Wake wake;
    if constexpr (kTicked) {
      if (per_vehicle() && slots() > 1) {
        wake = [this, last = id_of(slots() - 1)](const Msg& m) {
          if (m.vehicle_id() == last) {
            std::int64_t seen = last_tick_.load();
            while (m.tick() > seen && !last_tick_.compare_exchange_weak(seen, m.tick())) {
            }
            return true;
          }
          return m.tick() <= last_tick_.load();
        };
      }
    }
    reader_ = std::make_unique<dds::Reader<Msg>>(participant, profile, callback_, 64, filter,
                                                 port().topic, per_vehicle(), std::move(wake));
  }
  void close() override { reader_.reset(); }
  int matched() const override { return reader_ ? reader_->matched() : 0; }

  bool gather(std::int64_t want) override {
    const Tick t = port().tick;
    if (t == Tick::kEvery) return true;
    if (t == Tick::kNewest) return gather_realtime(false);
    if (want < 0) return true;
    // A type without a tick (sim/hello) can only be read every sample or newest.
    if constexpr (kTicked) {
      bool all = true;
      for (std::size_t i = 0; i < values_.size(); ++i) {
        auto& v = values_[i];
        if (v && v->tick() == want) continue;
        if (auto m = reader_->take_tick(want, id_of(i))) v = m;
        all = all && v && v->tick() == want;
      }
      return all;
    } else {
      throw std::logic_error(port().topic + " has no tick: read it every sample or newest");
    }
  }
  bool gather_realtime(bool trigger) override {
    if (trigger) {
      // A tick on each new sample of the last vehicle: the writer writes every vehicle's sample
      // of a tick in order, so the others' are in by then, and each takes its newest.
      const std::size_t last = values_.size() - 1;
      auto m = reader_->take_newest(id_of(last));
      if (!m) return false;
      values_[last] = std::move(m);
      for (std::size_t i = 0; i < last; ++i) {
        if (auto o = reader_->take_newest(id_of(i))) values_[i] = std::move(o);
      }
      return true;
    }
    for (std::size_t i = 0; i < values_.size(); ++i) {
      if (auto m = reader_->latest(id_of(i))) values_[i] = m;
    }
    return true;
  }
  std::uint64_t superseded() const override { return reader_ ? reader_->superseded() : 0; }
  std::optional<TickInfo> stamp() const override {
    if constexpr (kTicked && HasTime<Msg>::value) {
      // The last vehicle's: in realtime the trigger's (see gather_realtime), in lockstep all agree.
      for (auto it = values_.rbegin(); it != values_.rend(); ++it) {
        if (*it) return TickInfo{(*it)->tick(), (*it)->time_s(), 0.0};
      }
    }
    return std::nullopt;
  }
  bool holds(std::size_t i) const override { return of(i) != nullptr; }

 private:
  const Msg* at(std::size_t i) const {
    return i < values_.size() && values_[i] ? &*values_[i] : nullptr;
  }
  Callback callback_;
  std::function<void(const Msg&)> watch_;
  std::unique_ptr<dds::Reader<Msg>> reader_;
  std::vector<std::optional<Msg>> values_;   // per vehicle slot (one for a world topic)
  std::atomic<std::int64_t> last_tick_{-2};  // the newest tick of the last vehicle's samples
};

// An output port.
template <typename Msg>
class Output final : public detail::OutputBase {
 public:
  using OutputBase::OutputBase;
  void write(Msg& sample) { writer_->write(sample); }
  void open(dds::Participant& participant, const std::string& profile) override {
    writer_ = std::make_unique<dds::Writer<Msg>>(participant, profile, port().topic);
  }
  void close() override { writer_.reset(); }
  int matched() const override { return writer_ ? writer_->matched() : 0; }
  bool flush(double timeout_s) override { return writer_ && writer_->flush(timeout_s); }
  std::uint64_t written() const override { return writer_ ? writer_->written() : 0; }

 private:
  std::unique_ptr<dds::Writer<Msg>> writer_;
};

// The vehicle a service flies on, tick k: vehicle/estimate in a run with an estimator, else the
// truth on vehicle/state (Service::vehicle_input()). A run declares one of the two; --help and
// --ports, which describe every run, list both.
struct VehicleInput {
  Input<msg::VehicleEstimate>* estimate = nullptr;
  Input<msg::VehicleState>* truth = nullptr;
  bool estimated() const { return estimate != nullptr; }
  // The sample of the tick (a step only runs once it is there).
  VehicleSample sample() const { return estimate ? from_msg(**estimate) : from_msg(**truth); }
};

// The readers of every role's ack topic (table::ack_topics()), declared by Service::acks().
struct AckInputs {
  std::vector<Input<msg::LockstepAck>*> topics;
};

class Service {
 public:
  Service(std::string role, const ServiceOptions& options, Kind kind,
          ReaderQos reader_qos = ReaderQos::kData);
  virtual ~Service();
  Service(const Service&) = delete;
  Service& operator=(const Service&) = delete;

  // The whole life of the service; returns the process exit status. Throws dds::DdsError (or
  // what a step throws) on failure.
  int run();
  // Ends the run at the next wake-up; safe from any thread.
  void request_stop();

  const std::string& role() const { return role_; }
  // The program its hello names (default: this process's executable; the composed process names
  // the executable whose service it hosts).
  void set_executable(std::string name) { executable_ = std::move(name); }
  // The composed process's in-process bus (dds::LocalBus), shared by its services; before run().
  void set_local_bus(dds::LocalBus* bus) { local_bus_ = bus; }
  // Every port, in declaration order (the skeleton's own included).
  std::vector<Port> ports();
  // The ports block of --help.
  std::string ports_help();
  // One line per port for --ports: "reads|writes TOPIC TYPE TICK NEED NOTE".
  std::string ports_table();

 protected:
  template <typename Msg>
  Input<Msg>& input(Tick tick, Need need = Need::kRequired, std::string note = {}) {
    static_assert(!std::is_same_v<Msg, msg::LockstepAck>, "acks are read with acks()");
    return add_input<Msg>(tick, need, std::move(note), nullptr);
  }
  // An input that only some runs have (the controller reads vehicle/estimate in a run with an
  // estimator, vehicle/state otherwise): declared when `present`, nullptr otherwise. --help and
  // --ports, which describe every run, list it always.
  template <typename Msg>
  Input<Msg>* input_if(bool present, Tick tick, Need need = Need::kRequired,
                       std::string note = {}) {
    if (!present && !describing()) return nullptr;
    return &input<Msg>(tick, need, std::move(note));
  }
  // The vehicle this service flies on (VehicleInput), declared here.
  VehicleInput vehicle_input() {
    const bool estimated = scenario().services.has("estimator");
    // Braced initialisers run in order: the estimate's port is declared first, as it is listed.
    return VehicleInput{input_if<msg::VehicleEstimate>(estimated, Tick::kCurrent, Need::kRequired,
                                                       "runs with an estimator"),
                        input_if<msg::VehicleState>(!estimated, Tick::kCurrent, Need::kRequired,
                                                    "runs without one")};
  }
  // Every sample of `Msg` to `each`, from the listener thread (lock what it touches).
  template <typename Msg>
  Input<Msg>& input(std::function<void(const Msg&)> each, std::string note = {}) {
    static_assert(!std::is_same_v<Msg, msg::LockstepAck>, "acks are read with acks()");
    return add_input<Msg>(Tick::kEvery, Need::kOptional, std::move(note), std::move(each));
  }
  // Every ack of every role to `each`, as input(each) does: one reader per ack topic of the table
  // (sim/ack/ROLE, sim/ack/observer; those of roles the run lacks match nothing). Only an ack
  // naming its topic's role reaches `each`: the reader refuses (counts and logs) any other, so a
  // role answers only as itself. Once per service.
  AckInputs& acks(std::function<void(const msg::LockstepAck&)> each, std::string note = {}) {
    if (ack_inputs_) throw std::logic_error(role_ + ": acks() declared twice");
    ack_inputs_ = std::make_unique<AckInputs>();
    for (const std::string& topic : table::ack_topics()) {
      ack_inputs_->topics.push_back(
          &add_input<msg::LockstepAck>(Tick::kEvery, Need::kOptional, note, each, topic));
    }
    return *ack_inputs_;
  }
  template <typename Msg>
  Output<Msg>& output(std::string note = {}) {
    auto out = std::make_unique<Output<Msg>>(
        make_port<Msg>(true, Tick::kNewest, Need::kOptional, std::move(note)));
    Output<Msg>& ref = *out;
    outputs_.push_back(std::move(out));
    return ref;
  }
  // The output whose sample tagged k answers tick k in lockstep, in place of sim/ack: write it
  // last in step(). One message less per tick on the critical path.
  template <typename Msg>
  Output<Msg>& answer(std::string note = {}) {
    Port port = make_port<Msg>(true, Tick::kNewest, Need::kOptional, std::move(note));
    port.answers = true;
    auto out = std::make_unique<Output<Msg>>(std::move(port));
    Output<Msg>& ref = *out;
    outputs_.push_back(std::move(out));
    return ref;
  }

  // Before any DDS entity exists (listeners may call back as soon as they do): open files.
  virtual void before_open() {}
  // After the ports are open and announced, before readiness: publish latched data, plan.
  virtual void on_open() {}
  // One tick (Kind::kTicking).
  virtual void step(const TickInfo&) {}
  // The run after readiness. The default runs the ticks (Kind::kTicking) or waits for the end
  // marker (Kind::kListener, Kind::kPassive); the master overrides it. Returns the exit status.
  virtual int loop();

  // For loops.
  bool wait(const std::function<bool()>& pred, double timeout_s);
  bool stopping() const;
  // In on_open(), before readiness: waits up to run.ready_timeout_s for `came` (a latched input
  // of `what`, written by the role `writer`, has come). False when this service is asked to stop
  // meanwhile; throws "no WHAT within run.ready_timeout_s = T s (is WRITER (EXE) running?)" when
  // it did not come.
  bool wait_latched(const std::function<bool()>& came, const std::string& what,
                    const std::string& writer);
  // How long a lockstep service waits at its end for its readers to acknowledge what it wrote,
  // and the slice it waits in (a stop request ends the wait between slices).
  static constexpr double kLockstepFlushS = 60.0;
  static constexpr double kFlushSliceS = 0.25;
  bool ended() const { return end_tick_.load() >= 0; }  // the end-of-run marker arrived
  const Scenario& scenario() const { return options_.scenario; }
  // This service steps at the ticks that are multiples of this (its section's rate_hz).
  std::uint32_t period_ticks() const { return period_; }
  // The period the hello of `service` announced (1 if unknown).
  std::uint32_t period_of(const std::string& service) const;
  // The topic whose samples answer the ticks of `service` (its hello's answer port), or "" when
  // it answers on its ack topic.
  std::string answer_topic_of(const std::string& service) const;
  const ServiceOptions& options() const { return options_; }
  bool lockstep() const { return options_.scenario.run.mode == TimeMode::kLockstep; }
  // Made for --help or --ports (no scenario file, no run): describing every run at once.
  bool describing() const { return options_.scenario_file.empty(); }
  // The vehicle being stepped (TickInfo::vehicle): its id and index; outside a step, the first.
  std::uint32_t vehicle_id() const { return vehicle_ids_[current_]; }
  std::size_t vehicle_index() const { return current_; }
  std::size_t vehicle_count() const { return vehicle_ids_.size(); }
  // One T per vehicle of the run, the i-th made by make(i): a service's per-vehicle state.
  template <typename T, typename Make>
  std::vector<T> per_vehicle(Make make) const {
    std::vector<T> out;
    out.reserve(vehicle_count());
    for (std::size_t i = 0; i < vehicle_count(); ++i) out.push_back(make(i));
    return out;
  }
  // The id of the run's world topics and hellos: the first vehicle's (run.vehicle_id).
  std::uint32_t run_vehicle_id() const { return options_.scenario.run.vehicle_id; }
  dds::Participant& participant() { return *participant_; }
  // Answers `tick` on this role's ack topic (table::ack_topic).
  void ack(std::int64_t tick);
  // The executable playing `service`, as its hello says (else the scenario's, else "?").
  std::string executable_of(const std::string& service) const;
  // "role (executable)".
  std::string who(const std::string& service) const;
  // The services whose hellos this one waits for before readiness: the run's roles, then the
  // observers that said hello.
  std::vector<std::string> run_services() const;
  // Services of the run (other than this one) that have announced done.
  bool all_done() const;
  // Samples this service's own writers wrote so far, per topic.
  std::map<std::string, std::uint64_t> own_counts() const;
  // What the hellos said, per incarnation (this service's own among them, by origin()).
  std::map<dds::Origin, Incarnation> incarnations() const;
  // This service's participant, as the readers of its samples see it (dds::origin_of).
  dds::Origin origin() const;
  // What the hellos said, by service name.
  std::map<std::string, Peer> peers() const;
  // This service's own timing (the tick loop keeps it; a master with its own loop adds to it).
  Timing& timing() { return timing_; }

 private:
  template <typename Msg>
  Port make_port(bool writes, Tick tick, Need need, std::string note,
                 std::string topic = Topic<Msg>::kName) const {
    Port p;
    p.topic = std::move(topic);
    p.type = Topic<Msg>::kType;
    p.hash = std::string(msg::type_hash(p.type));
    p.writes = writes;
    p.tick = tick;
    p.need = need;
    p.note = std::move(note);
    return p;
  }
  template <typename Msg>
  Input<Msg>& add_input(Tick tick, Need need, std::string note,
                        std::function<void(const Msg&)> each,
                        std::string topic = Topic<Msg>::kName) {
    std::function<void(const Msg&)> watch;
    if constexpr (std::is_same_v<Msg, msg::SimClock>) {
      watch = [this](const msg::SimClock& c) {
        if (c.end_of_run()) on_end(c.tick());
      };
    }
    if constexpr (std::is_same_v<Msg, msg::SimEnd>) {
      watch = [this](const msg::SimEnd& e) { on_end(e.tick()); };
    }
    auto in = std::make_unique<Input<Msg>>(
        make_port<Msg>(false, tick, need, std::move(note), std::move(topic)), std::move(each),
        std::move(watch));
    Input<Msg>& ref = *in;
    inputs_.push_back(std::move(in));
    return ref;
  }
  void complete_ports();
  std::string profile_for(const Port& port) const;
  void open();
  void close();
  void announce(bool done);
  void on_hello(const msg::ServiceHello& h);
  void on_end(std::int64_t tick);
  void wait_for_hellos();
  void check_types();
  void wait_matched();
  void finish();
  bool gather(std::int64_t tick, TickInfo& info);
  int tick_loop();

  std::string role_;
  ServiceOptions options_;
  Kind kind_;
  ReaderQos reader_qos_;
  std::string executable_;
  bool ports_complete_ = false;
  std::vector<std::unique_ptr<detail::InputBase>> inputs_;
  std::vector<std::unique_ptr<detail::OutputBase>> outputs_;
  std::vector<std::uint32_t> vehicle_ids_;    // the run's vehicles, in order
  std::size_t current_ = 0;                   // the index of the vehicle being stepped
  std::vector<int> input_writers_;            // writers the hellos announce, per input
  std::vector<std::uint32_t> input_periods_;  // the period of each input's writer
  std::uint32_t period_ = 1;
  Output<msg::LockstepAck>* ack_ = nullptr;
  std::unique_ptr<AckInputs> ack_inputs_;
  bool answers_by_output_ = false;  // an answer() output replaces the per-tick acks
  Timing timing_;
  std::atomic<std::int64_t> end_tick_{-1};
  std::atomic<bool> stop_{false};
  mutable std::mutex peers_mutex_;
  std::map<std::string, Peer> peers_;
  std::map<dds::Origin, Incarnation> incarnations_;
  // Declared last among the DDS parts so it goes first: the ports' entities belong to it.
  std::unique_ptr<dds::Participant> participant_;
  dds::LocalBus* local_bus_ = nullptr;
  std::unique_ptr<dds::Writer<msg::ServiceHello>> hello_writer_;
  std::unique_ptr<dds::Reader<msg::ServiceHello>> hello_reader_;
};

// What makes a service: its executable's name, the --help text above the ports, and the
// constructor. Each service library exports one (NAMESPACE::factory()); an executable's main()
// and the composed process (all services in one process, one thread each) use them.
struct Factory {
  const char* executable;
  const char* about;
  std::function<std::unique_ptr<Service>(const ServiceOptions&)> make;
};

template <typename S>
Factory factory_of(const char* executable, const char* about) {
  return {executable, about, [](const ServiceOptions& o) { return std::make_unique<S>(o); }};
}

// The whole main() of a service executable: --help (about + ports + options), --ports, the
// common options, SIGINT/SIGTERM to request_stop(), errors to stderr with exit status 1.
// `make` builds the service from the parsed options.
int main(int argc, char** argv, const std::string& about,
         const std::function<std::unique_ptr<Service>(const ServiceOptions&)>& make,
         const std::function<bool(int&, int, char**)>& extra = nullptr,
         const std::string& extra_help = {});

// Runs every service `factories` makes in this process, one thread each (DDS delivers between them
// in-process), until all are done; a failure stops the others. Returns the first non-zero status.
int run_together(const ServiceOptions& options, const std::vector<Factory>& factories);

}  // namespace uav::service
