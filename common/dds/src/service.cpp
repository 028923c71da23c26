#include "uav/service.hpp"

#include <pthread.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "uav/fatal.hpp"
#include "uav/paths.hpp"

namespace uav::service {
namespace {

// By Tick: the word of --ports and the words of --help.
constexpr const char* kTickName[] = {"current", "previous", "newest", "every"};
constexpr const char* kTickHelp[] = {"tick k", "tick k-1", "newest", "every sample"};
const char* tick_name(Tick t) { return kTickName[static_cast<int>(t)]; }
const char* tick_help(Tick t) { return kTickHelp[static_cast<int>(t)]; }

std::string count_of(int n, const char* what) {
  return std::to_string(n) + " " + what + (n == 1 ? "" : "s");
}

}  // namespace

Service::Service(std::string role, const ServiceOptions& options, Kind kind, ReaderQos reader_qos)
    : role_(std::move(role)),
      options_(options),
      kind_(kind),
      reader_qos_(reader_qos),
      period_(options.scenario.period_ticks(role_)) {
  for (std::size_t i = 0; i < options.scenario.vehicle_count(); ++i) {
    vehicle_ids_.push_back(options.scenario.vehicle_spec(i).id);
  }
  try {
    executable_ = paths::program_name();
  } catch (const std::exception&) {
    executable_ = "?";
  }
}

Service::~Service() { close(); }

void Service::close() {
  // One service at a time in a process. With several services in one process (uav_composed),
  // Fast DDS 2.9.1 links their readers and writers directly (intra-process delivery), and a
  // reader deleted while another participant of the process is being deleted can remove itself
  // from a writer that is already gone: a crash at exit seen about once in 300 composed runs
  // (StatefulWriter::matched_reader_remove from ~StatefulReader). Tearing down one service
  // after the other costs a few milliseconds once, at the end.
  static std::mutex teardown;
  std::lock_guard<std::mutex> lock(teardown);
  // Entities before their participant (Fast DDS refuses to delete a participant that has any).
  for (auto& in : inputs_) in->close();
  for (auto& out : outputs_) out->close();
  hello_reader_.reset();
  hello_writer_.reset();
  participant_.reset();
}

void Service::request_stop() {
  stop_.store(true);
  if (participant_) participant_->waker().request_stop();
}

bool Service::stopping() const {
  return stop_.load() || (participant_ && participant_->waker().stop_requested());
}

bool Service::wait_latched(const std::function<bool()>& came, const std::string& what,
                           const std::string& writer) {
  const double timeout_s = scenario().run.ready_timeout_s;
  if (wait(came, timeout_s)) return true;
  if (stopping()) return false;
  throw std::runtime_error("no " + what + " within run.ready_timeout_s = " +
                           format_number(timeout_s) + " s (is " + who(writer) + " running?)");
}

bool Service::wait(const std::function<bool()>& pred, double timeout_s) {
  return participant_->waker().wait_until(pred, std::chrono::duration<double>(timeout_s));
}

void Service::complete_ports() {
  if (ports_complete_) return;
  ports_complete_ = true;
  // The end of the run: from sim/end (latched, written once), unless the service reads sim/clock
  // each tick anyway (its end_of_run sample) or is the one that writes them.
  bool has_end = false;
  for (const auto& in : inputs_) {
    has_end = has_end || in->port().topic == "sim/clock" || in->port().topic == "sim/end";
  }
  for (const auto& out : outputs_) has_end = has_end || out->port().topic == "sim/end";
  if (!has_end) input<msg::SimEnd>(Tick::kNewest, Need::kOptional, "end of run");
  for (const auto& out : outputs_) answers_by_output_ = answers_by_output_ || out->port().answers;
  if (kind_ == Kind::kTicking || kind_ == Kind::kListener) {
    // On this role's own ack topic: the permissions let it write no other.
    auto out = std::make_unique<Output<msg::LockstepAck>>(make_port<msg::LockstepAck>(
        true, Tick::kNewest, Need::kOptional,
        kind_ == Kind::kTicking && !answers_by_output_ ? "ready (-1), then every tick"
                                                       : "ready (-1)",
        table::ack_topic(role_)));
    ack_ = out.get();
    outputs_.push_back(std::move(out));
  }
}

std::vector<Port> Service::ports() {
  complete_ports();
  std::vector<Port> out;
  for (const auto& in : inputs_) out.push_back(in->port());
  for (const auto& o : outputs_) out.push_back(o->port());
  return out;
}

std::string Service::ports_help() {
  std::ostringstream s;
  for (const Port& p : ports()) {
    s << "  " << (p.writes ? "writes " : "reads  ") << p.topic;
    if (!p.writes) {
      s << " (" << tick_help(p.tick) << (p.need == Need::kOptional ? ", optional" : "") << ")";
    }
    if (!p.note.empty()) s << ": " << p.note;
    s << "\n";
  }
  return s.str();
}

std::string Service::ports_table() {
  std::ostringstream s;
  for (const Port& p : ports()) {
    s << (p.writes ? "writes" : "reads") << " " << p.topic << " " << p.type << " "
      << (p.writes ? "-" : tick_name(p.tick)) << " "
      << (p.writes ? "-" : (p.need == Need::kRequired ? "required" : "optional")) << " " << p.note
      << "\n";
  }
  return s.str();
}

std::string Service::profile_for(const Port& port) const {
  const table::TopicRow& row = table::topic(port.topic);
  if (!port.writes && reader_qos_ == ReaderQos::kRecord) return std::string(row.record);
  if (!port.writes && reader_qos_ == ReaderQos::kView) return std::string(table::view_profile(row));
  return std::string(table::profile(row, !lockstep()));
}

void Service::open() {
  participant_ = std::make_unique<dds::Participant>(
      options_.domain, role_, options_.qos_file, dds::participant_profile(lockstep()),
      dds::run_partitions(options_.run_id, kind_ == Kind::kPassive), local_bus_);
  if (stop_.load()) participant_->waker().request_stop();
  if (kind_ != Kind::kPassive) {
    const table::TopicRow& hello = table::topic("sim/hello");
    hello_reader_ = std::make_unique<dds::Reader<msg::ServiceHello>>(
        *participant_, std::string(hello.lockstep),
        [this](const msg::ServiceHello& h) { on_hello(h); });
    hello_writer_ = std::make_unique<dds::Writer<msg::ServiceHello>>(*participant_,
                                                                     std::string(hello.lockstep));
  }
  for (auto& in : inputs_) {
    in->bind_vehicles(vehicle_ids_, &current_);
    in->open(*participant_, profile_for(in->port()));
  }
  for (auto& out : outputs_) out->open(*participant_, profile_for(out->port()));
}

void Service::announce(bool done) {
  msg::ServiceHello h;
  h.vehicle_id(run_vehicle_id());
  h.service(role_);
  h.executable(executable_.substr(0, 64));
  h.done(done);
  h.period_ticks(period_);
  for (const Port& p : ports()) {
    msg::PortInfo info;
    info.topic(p.topic);
    info.type_name(p.type);
    info.type_hash(p.hash);
    info.writes(p.writes);
    info.answers(p.answers);
    h.ports().push_back(info);
  }
  if (done) {
    h.steps(timing_.steps);
    h.step_s(timing_.step_s);
    h.wait_s(timing_.wait_s);
    for (const auto& out : outputs_) {
      msg::TopicCount c;
      c.topic(out->port().topic);
      c.samples(out->written());
      h.counts().push_back(c);
    }
    // Per topic read through an inbox (not every sample to a callback): what it never took
    // because a newer sample replaced it (0 included, so a run shows which readers could skip).
    std::map<std::string, std::uint64_t> superseded;
    for (const auto& in : inputs_) {
      if (in->port().tick != Tick::kEvery) superseded[in->port().topic] += in->superseded();
    }
    for (const auto& [topic, n] : superseded) {
      msg::TopicCount c;
      c.topic(topic);
      c.samples(n);
      h.superseded().push_back(c);
    }
  }
  hello_writer_->write(h);
}

void Service::on_hello(const msg::ServiceHello& h) {
  if (h.vehicle_id() != run_vehicle_id()) return;
  {
    std::lock_guard<std::mutex> lock(peers_mutex_);
    Peer& peer = peers_[h.service().to_string()];
    peer.service = h.service().to_string();
    peer.executable = h.executable().to_string();
    peer.done = h.done();
    peer.period_ticks = std::max<std::uint32_t>(1, h.period_ticks());
    peer.ports.clear();
    for (const auto& p : h.ports()) {
      Port port;
      port.topic = p.topic().to_string();
      port.type = p.type_name().to_string();
      port.hash = p.type_hash().to_string();
      port.writes = p.writes();
      port.answers = p.answers();
      peer.ports.push_back(port);
    }
    if (h.done()) {
      peer.timing.steps += h.steps();
      peer.timing.step_s += h.step_s();
      peer.timing.wait_s += h.wait_s();
    }
    // Per incarnation: the participant that wrote this hello (a restarted service is a new one,
    // with counts of its own; one that died never reports any).
    auto [it, added] = incarnations_.try_emplace(dds::callback_origin());
    Incarnation& inc = it->second;
    if (added) {
      inc.service = peer.service;
      for (const auto& [origin, other] : incarnations_) {
        if (origin != it->first && other.service == inc.service) ++inc.number;
      }
    }
    inc.executable = peer.executable;
    if (h.done() && !inc.done) {
      inc.done = true;
      for (const auto& c : h.counts()) inc.written[c.topic().to_string()] += c.samples();
      for (const auto& c : h.superseded()) inc.superseded[c.topic().to_string()] += c.samples();
    }
  }
  participant_->waker().notify();
}

void Service::on_end(std::int64_t tick) {
  end_tick_.store(std::max<std::int64_t>(tick, 0));
  if (participant_) participant_->waker().notify();
}

std::vector<std::string> Service::run_services() const {
  std::vector<std::string> out;
  for (const auto& r : table::roles()) {
    if (scenario().services.has(std::string(r.name))) out.emplace_back(r.name);
  }
  std::lock_guard<std::mutex> lock(peers_mutex_);
  for (const auto& [name, peer] : peers_) {
    if (table::is_observer(name)) out.push_back(name);
  }
  return out;
}

std::string Service::executable_of(const std::string& service) const {
  {
    std::lock_guard<std::mutex> lock(peers_mutex_);
    auto it = peers_.find(service);
    if (it != peers_.end() && !it->second.executable.empty()) return it->second.executable;
  }
  auto it = scenario().services.executables.find(service);
  if (it != scenario().services.executables.end()) {
    const std::string& e = it->second;
    return e.substr(e.find_last_of('/') + 1);
  }
  return "?";
}

std::string Service::who(const std::string& service) const {
  return service + " (" + executable_of(service) + ")";
}

void Service::wait_for_hellos() {
  std::vector<std::string> roles;
  for (const auto& r : table::roles()) {
    if (scenario().services.has(std::string(r.name))) roles.emplace_back(r.name);
  }
  const std::size_t observers = scenario().run.observers;
  const auto missing = [&] {
    std::vector<std::string> out;
    std::lock_guard<std::mutex> lock(peers_mutex_);
    for (const auto& r : roles) {
      if (peers_.count(r) == 0) out.push_back(r);
    }
    std::size_t seen = 0;
    for (const auto& [name, peer] : peers_) seen += table::is_observer(name) ? 1 : 0;
    if (seen < observers) {
      out.push_back(std::to_string(observers - seen) +
                    " observer(s) (run.observers = " + std::to_string(observers) + ")");
    }
    return out;
  };
  if (wait([&] { return missing().empty(); }, scenario().run.ready_timeout_s)) return;
  if (stopping()) throw dds::DdsError(role_ + ": stopped before the run started");
  std::string list;
  for (const auto& m : missing()) {
    list += (list.empty() ? "" : ", ") + (table::role(m) != nullptr ? who(m) : m);
  }
  throw dds::DdsError(role_ + ": no hello on sim/hello within run.ready_timeout_s = " +
                      format_number(scenario().run.ready_timeout_s) + " s from: " + list +
                      " (not started, crashed, or on another DDS domain)");
}

void Service::check_types() {
  std::lock_guard<std::mutex> lock(peers_mutex_);
  for (const auto& [name, peer] : peers_) {
    for (const Port& p : peer.ports) {
      const table::TopicRow* row = nullptr;
      for (const auto& r : table::topics()) {
        if (r.name == p.topic) row = &r;
      }
      if (row == nullptr) continue;  // a topic this build does not know: not ours to check
      const std::string hash(msg::type_hash(row->type));
      if (p.type == row->type && p.hash == hash) continue;
      throw dds::DdsError(role_ + ": type mismatch on " + p.topic + ": " + name + " (" +
                          peer.executable + ") " + (p.writes ? "writes" : "reads") + " it as " +
                          p.type + " with IDL hash " + p.hash + ", but this build has " +
                          std::string(row->type) + " with IDL hash " + hash +
                          ": the two were built from different versions of idl/uav_msgs.idl");
    }
  }
}

void Service::wait_matched() {
  struct Condition {
    detail::PortBase* port;
    int expected;
    std::string peers;
  };
  std::vector<Condition> conditions;
  input_writers_.assign(inputs_.size(), 0);
  input_periods_.assign(inputs_.size(), 1);
  {
    std::lock_guard<std::mutex> lock(peers_mutex_);
    std::uint32_t period = 1;  // of the (last) writer counted
    const auto count = [&](const std::string& topic, bool writes, std::string& names) {
      int n = 0;
      for (const auto& [name, peer] : peers_) {
        if (peer.done) continue;
        for (const Port& p : peer.ports) {
          if (p.topic == topic && p.writes == writes) {
            ++n;
            period = peer.period_ticks;
            names += (names.empty() ? "" : ", ") + name + " (" + peer.executable + ")";
            break;
          }
        }
      }
      return n;
    };
    for (std::size_t i = 0; i < inputs_.size(); ++i) {
      const Port& p = inputs_[i]->port();
      std::string names;
      period = 1;
      const int writers = count(p.topic, true, names);
      input_writers_[i] = writers;
      input_periods_[i] = p.period_ticks > 0 ? p.period_ticks : period;
      if (writers == 0 && p.need == Need::kRequired &&
          (p.tick == Tick::kCurrent || p.tick == Tick::kPrevious)) {
        throw dds::DdsError(role_ + " reads " + p.topic +
                            " (required) but no service of the run writes it");
      }
      if (!table::topic(p.topic).latched && writers > 0) {
        conditions.push_back({inputs_[i].get(), writers, names});
      }
    }
    for (auto& out : outputs_) {
      const Port& p = out->port();
      std::string names;
      const int readers = count(p.topic, false, names);
      if (!table::topic(p.topic).latched && readers > 0) {
        conditions.push_back({out.get(), readers, names});
      }
    }
  }
  const auto all_matched = [&] {
    for (const auto& c : conditions) {
      if (c.port->matched() < c.expected) return false;
    }
    return true;
  };
  if (wait(all_matched, scenario().run.ready_timeout_s)) return;
  if (stopping()) throw dds::DdsError(role_ + ": stopped before the run started");
  std::ostringstream s;
  s << role_
    << ": not ready after run.ready_timeout_s = " << format_number(scenario().run.ready_timeout_s)
    << " s:";
  for (const auto& c : conditions) {
    const int m = c.port->matched();
    if (m >= c.expected) continue;
    const Port& p = c.port->port();
    s << " " << p.topic << (p.writes ? " writer" : " reader") << " matched " << m << " of "
      << count_of(c.expected, p.writes ? "reader" : "writer") << " [" << c.peers
      << "], QoS profile '" << profile_for(p) << "';";
  }
  s << " an endpoint that never matches has an incompatible QoS for this time mode or a "
       "data representation other than XCDR1 (docs/ARCHITECTURE.md)";
  throw dds::DdsError(s.str());
}

void Service::ack(std::int64_t tick) {
  msg::LockstepAck a;
  a.vehicle_id(vehicle_id());
  a.service(role_);
  a.tick(tick);
  ack_->write(a);
}

bool Service::all_done() const {
  std::lock_guard<std::mutex> lock(peers_mutex_);
  for (const auto& [name, peer] : peers_) {
    if (name == role_ || table::is_observer(name)) continue;
    if (!peer.done) return false;
  }
  for (const auto& [role, exe] : scenario().services.executables) {
    (void)exe;
    if (role != role_ && peers_.count(role) == 0) return false;
  }
  return true;
}

std::map<dds::Origin, Incarnation> Service::incarnations() const {
  std::lock_guard<std::mutex> lock(peers_mutex_);
  return incarnations_;
}

dds::Origin Service::origin() const { return participant_->origin(); }

std::map<std::string, std::uint64_t> Service::own_counts() const {
  std::map<std::string, std::uint64_t> out;
  for (const auto& o : outputs_) out[o->port().topic] += o->written();
  return out;
}

std::map<std::string, Peer> Service::peers() const {
  std::lock_guard<std::mutex> lock(peers_mutex_);
  return peers_;
}

std::string Service::answer_topic_of(const std::string& service) const {
  std::lock_guard<std::mutex> lock(peers_mutex_);
  auto it = peers_.find(service);
  if (it == peers_.end()) return {};
  for (const Port& p : it->second.ports) {
    if (p.writes && p.answers) return p.topic;
  }
  return {};
}

std::uint32_t Service::period_of(const std::string& service) const {
  std::lock_guard<std::mutex> lock(peers_mutex_);
  auto it = peers_.find(service);
  return it == peers_.end() ? 1 : it->second.period_ticks;
}

bool Service::gather(std::int64_t tick, TickInfo& info) {
  const bool ls = lockstep();
  bool ready = true;
  bool trigger_seen = false;
  std::optional<TickInfo> stamp;
  std::vector<detail::InputBase*> newest;  // realtime: the inputs that take their newest sample
  for (std::size_t i = 0; i < inputs_.size(); ++i) {
    auto& in = *inputs_[i];
    const Tick t = in.port().tick;
    if (t == Tick::kEvery) continue;
    // Absent: an optional input no service of the run writes (a required one failed readiness).
    if ((t == Tick::kPrevious || t == Tick::kCurrent) && input_writers_[i] == 0) continue;
    // Realtime: the first kCurrent input is the trigger (a new sample of it is a tick); every
    // other input contributes its newest sample.
    const bool trigger = t == Tick::kCurrent && !trigger_seen;
    if (t == Tick::kCurrent) trigger_seen = true;
    // The sample a tick uses: the writer's newest at or before tick (kCurrent) or before it
    // (kPrevious), on the writer's own period.
    const std::int64_t q = input_periods_.empty() ? 1 : input_periods_[i];
    const std::int64_t want = t == Tick::kCurrent ? (tick / q) * q
                              : tick > 0          ? ((tick - 1) / q) * q
                                                  : -1;
    if (!ls && !trigger) {
      newest.push_back(&in);
      continue;
    }
    const bool ok = ls ? in.gather(want) : in.gather_realtime(true);
    ready = ready && ok;
    if (t == Tick::kCurrent && !stamp) stamp = in.stamp();
  }
  if (!ready || !stamp) return false;
  info = *stamp;
  // Realtime: a service of a slower rate steps on the trigger samples of its own ticks only.
  if (!ls && info.tick % period_ != 0) return false;
  // Realtime: the other inputs take their newest sample only for a tick that runs, so what a
  // reader counts as taken is what a step used, and what it counts superseded is what no step
  // ever saw.
  for (detail::InputBase* in : newest) in->gather_realtime(false);
  info.dt_s = scenario().run.dt() * period_;
  return true;
}

int Service::tick_loop() {
  using Clock = std::chrono::steady_clock;
  std::int64_t next = 0;
  auto waiting_since = Clock::now();
  while (!stopping()) {
    TickInfo t;
    const bool got = wait([&] { return ended() || gather(next, t); }, 1.0);
    if (ended()) break;
    if (!got) continue;
    const auto start = Clock::now();
    // Waiting before tick 0 is the start of the run, not the cost of a tick.
    if (timing_.steps > 0)
      timing_.wait_s += std::chrono::duration<double>(start - waiting_since).count();
    // Each vehicle in turn, with its own samples (a vehicle without its sample of a kCurrent
    // input, which only realtime can leave out, is not stepped).
    for (std::size_t v = 0; v < vehicle_ids_.size(); ++v) {
      bool held = true;
      for (std::size_t i = 0; i < inputs_.size() && !lockstep(); ++i) {
        if (inputs_[i]->port().tick == Tick::kCurrent && input_writers_[i] > 0) {
          held = held && inputs_[i]->holds(v);
        }
      }
      if (!held) continue;
      current_ = v;
      t.vehicle = v;
      step(t);
      if (lockstep() && !answers_by_output_) ack(t.tick);
    }
    current_ = 0;
    waiting_since = Clock::now();
    timing_.step_s += std::chrono::duration<double>(waiting_since - start).count();
    ++timing_.steps;
    if (lockstep()) next = t.tick + period_;
  }
  return 0;
}

int Service::loop() {
  if (kind_ == Kind::kTicking) return tick_loop();
  while (!stopping() && !ended()) wait([this] { return ended(); }, 1.0);
  return 0;
}

void Service::finish() {
  if (kind_ == Kind::kPassive) return;
  // Every matched reader acknowledges what each writer wrote before the counts are final, so the
  // recorder has every sample once it reads "done". In realtime a reader that has not within 2 s
  // (3 s for the master) is let go. In lockstep a reader may be far behind and alive (a recorder
  // the machine starved for seconds: every sample it has not acknowledged dies with this
  // writer), so a writer waits for it up to kLockstepFlushS, in slices, unless told to stop.
  const double limit_s = lockstep() ? kLockstepFlushS : kind_ == Kind::kMaster ? 3.0 : 2.0;
  const auto start = std::chrono::steady_clock::now();
  for (auto& out : outputs_) {
    while (!out->flush(kFlushSliceS) && !stopping() &&
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() <
               limit_s) {
    }
  }
  announce(true);
  hello_writer_->flush(2.0);
}

int Service::run() {
  // Whatever happens, no listener may call into the derived class once run() is left: its
  // members are destroyed before this base class is.
  struct Closer {
    Service* service;
    ~Closer() { service->close(); }
  } closer{this};
  complete_ports();
  before_open();
  open();
  if (kind_ != Kind::kPassive) {
    announce(false);
    wait_for_hellos();
    check_types();
  }
  on_open();
  if (kind_ != Kind::kPassive) wait_matched();
  if (ack_ != nullptr) ack(-1);
  const int code = loop();
  if (const std::string why = participant_->waker().failure(); !why.empty()) {
    throw dds::DdsError(role_ + ": " + why);
  }
  finish();
  return code;
}

// ---- main ------------------------------------------------------------------------------------

namespace {

const char* kOptionsHelp =
    "\nOptions:\n"
    "  --scenario FILE  scenario YAML (required)\n"
    "  --domain N       DDS domain id (default: $UAV_DOMAIN, else 0)\n"
    "  --out DIR        run directory for outputs (default: .)\n"
    "  --run-id ID      the run: its DDS entities join the partition uav/ID, so runs on one\n"
    "                   domain never mix (default: $UAV_RUN_ID, else the default partition)\n"
    "  --qos FILE       Fast DDS XML QoS profiles (default: share/uav-follow/qos/profiles.xml\n"
    "                   next to this executable's bin directory)\n"
    "  --ports          the ports, one per line: reads|writes TOPIC TYPE TICK NEED NOTE\n"
    "  --help           this text\n";

// Signals go to one thread that asks the services to stop; their loops see it at once.
class SignalStop {
 public:
  SignalStop() {
    sigemptyset(&set_);
    sigaddset(&set_, SIGINT);
    sigaddset(&set_, SIGTERM);
    // Blocked before any other thread exists, so every Fast DDS thread inherits the mask.
    pthread_sigmask(SIG_BLOCK, &set_, nullptr);
    thread_ = std::thread([this] {
      int signal = 0;
      while (sigwait(&set_, &signal) == 0) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (done_) return;
        for (Service* s : services_) s->request_stop();
      }
    });
  }
  ~SignalStop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = true;
      services_.clear();
    }
    pthread_kill(thread_.native_handle(), SIGTERM);
    thread_.join();
  }
  void attach(std::vector<Service*> services) {
    std::lock_guard<std::mutex> lock(mutex_);
    services_ = std::move(services);
  }

 private:
  sigset_t set_;
  std::mutex mutex_;
  std::vector<Service*> services_;
  bool done_ = false;
  std::thread thread_;
};

int main_body(const std::string& name, int argc, char** argv, const std::string& about,
              const std::function<std::unique_ptr<Service>(const ServiceOptions&)>& make,
              const std::function<bool(int&, int, char**)>& extra, const std::string& extra_help) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h" || a == "--ports") {
      try {
        const std::unique_ptr<Service> s = make(ServiceOptions{});
        if (a == "--ports") {
          std::cout << s->ports_table();
        } else {
          std::cout << about << "Ports (role " << s->role() << "):\n"
                    << s->ports_help() << kOptionsHelp << extra_help;
        }
      } catch (...) {
        std::cerr << name << ": error: " << fatal::describe(std::current_exception()) << std::endl;
        return 1;
      }
      return 0;
    }
  }
  const ServiceOptions options =
      parse_service_options(argc, argv, about + kOptionsHelp + extra_help, extra);
  SignalStop signals;
  std::unique_ptr<Service> s;
  int code = 1;
  try {
    s = make(options);
    signals.attach({s.get()});
    code = s->run();
  } catch (...) {
    std::cerr << name << ": error: " << fatal::describe(std::current_exception()) << std::endl;
    code = 1;
  }
  signals.attach({});
  s.reset();
  return code;
}

}  // namespace

int main(int argc, char** argv, const std::string& about,
         const std::function<std::unique_ptr<Service>(const ServiceOptions&)>& make,
         const std::function<bool(int&, int, char**)>& extra, const std::string& extra_help) {
  const std::string name = fatal::program_of(argc, argv, "service");
  // Whatever fails, in this thread or another, the process says why and exits 1.
  return fatal::guarded_main(
      name, [&] { return main_body(name, argc, argv, about, make, extra, extra_help); });
}

int run_together(const ServiceOptions& options, const std::vector<Factory>& factories) {
  SignalStop signals;
  std::unique_ptr<dds::LocalBus> bus;  // outlives the services, whose ports it serves
  std::vector<std::unique_ptr<Service>> services;
  try {
    for (const Factory& f : factories) {
      services.push_back(f.make(options));
      services.back()->set_executable(f.executable);
    }
  } catch (...) {
    std::cerr << "uav_composed: error: " << fatal::describe(std::current_exception()) << std::endl;
    return 1;
  }
  std::vector<Service*> all;
  for (auto& s : services) all.push_back(s.get());
  // In-process delivery (dds::LocalBus) when this process is the whole lockstep run: every role
  // hosted (a swapped role's process reads and writes over DDS), without DDS Security (whose
  // access control acts on DDS endpoints). UAV_IN_PROCESS=dds turns it off.
  const char* in_process = std::getenv("UAV_IN_PROCESS");
  const char* security = std::getenv("UAV_SECURITY_DIR");
  bool whole = options.scenario.run.mode == TimeMode::kLockstep &&
               (in_process == nullptr || std::string(in_process) != "dds") &&
               (security == nullptr || *security == '\0');
  for (const auto& row : table::roles()) {
    if (!options.scenario.services.has(std::string(row.name))) continue;
    whole = whole && std::any_of(all.begin(), all.end(),
                                 [&](const Service* s) { return s->role() == row.name; });
  }
  if (whole) {
    const std::vector<std::string> topics = table::in_process_topics();
    bus = std::make_unique<dds::LocalBus>(topics);
    std::cerr << "uav_composed: the per-tick topics (" << topics.size()
              << ") go in-process; hellos, acks and latched topics over DDS" << std::endl;
  } else {
    std::cerr << "uav_composed: every topic over DDS (in-process delivery needs a lockstep run "
                 "of which this process plays every role, without DDS Security)"
              << std::endl;
  }
  for (Service* s : all) s->set_local_bus(bus.get());
  signals.attach(all);
  std::vector<int> codes(services.size(), 1);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < services.size(); ++i) {
    threads.emplace_back([&, i] {
      try {
        codes[i] = services[i]->run();
      } catch (...) {
        std::cerr << factories[i].executable << " (" << services[i]->role()
                  << "): error: " << fatal::describe(std::current_exception()) << std::endl;
        codes[i] = 1;
      }
      // As run.sh stops every process when one fails, a failed service stops the others.
      if (codes[i] != 0) {
        for (Service* s : all) s->request_stop();
      }
    });
  }
  for (auto& t : threads) t.join();
  signals.attach({});
  int code = 0;
  for (std::size_t i = 0; i < codes.size(); ++i) {
    if (codes[i] != 0) {
      std::cerr << "uav_composed: " << services[i]->role() << " (" << factories[i].executable
                << ") ended with status " << codes[i] << std::endl;
      if (code == 0) code = codes[i];
    }
  }
  services.clear();
  return code;
}

}  // namespace uav::service
