// DDS helpers: a participant built from the QoS profiles file, RAII typed writers and readers
// whose QoS is named by profile (control, latched, telemetry, record, ...), and the waker a
// service's loop sleeps on. The service skeleton (uav/service.hpp) is built on these.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <shared_mutex>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <typeinfo>
#include <utility>
#include <vector>

#include "uav/topics.hpp"
#include "uav/validate.hpp"

namespace uav::dds {

namespace fdds = eprosima::fastdds::dds;

class DdsError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Logs a QoS event of a reader or writer (deadline, liveliness, incompatible QoS).
void log_qos_event(const std::string& service, const char* topic, const std::string& what);

// True at most once per second (rate-limits a log).
class OncePerSecond {
 public:
  bool due() {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::seconds(1)) return false;
    last_ = now;
    return true;
  }

 private:
  std::chrono::steady_clock::time_point last_{};
};

// Logs refused samples of a reader (see validate.hpp).
void log_refusal(const std::string& service, const char* topic, std::uint64_t count,
                 const std::string& why);

// What a service's wait loop sleeps on: readers notify it when a sample arrives, and a stop
// request (a signal, through the service's main) wakes it for good. One per participant, so
// several services can live in one process.
class Waker {
 public:
  void notify();
  void request_stop();
  bool stop_requested() const { return stop_.load(); }
  // A listener's handler failed: remembers the first reason and stops the service.
  void fail(const std::string& why);
  std::string failure() const;
  // Waits until pred() holds, stop is requested, or the timeout passes. Returns pred().
  bool wait_until(const std::function<bool()>& pred, std::chrono::duration<double> timeout);

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::uint64_t generation_ = 0;
  std::atomic<bool> stop_{false};
  std::string failure_;
};

// Which participant wrote a sample: its writer's GUID prefix. Every service owns its participant
// and writes its hello and its data through it, so an origin names one incarnation of a service
// (a service restarted in a run is a new participant, with a new origin).
using Origin = std::array<std::uint8_t, 12>;
// The writer's origin of a sample.
Origin origin_of(const fdds::SampleInfo& info);
// "0f.01.2a...": for messages.
std::string to_string(const Origin& origin);
// Inside a reader's callback: the origin of the sample it is handling (all zeros elsewhere). Set
// per thread by the reader around each call, so a callback's signature stays the sample alone.
const Origin& callback_origin();
class CallbackOrigin {
 public:
  explicit CallbackOrigin(const Origin& origin);
  ~CallbackOrigin();
  CallbackOrigin(const CallbackOrigin&) = delete;
  CallbackOrigin& operator=(const CallbackOrigin&) = delete;

 private:
  Origin previous_;
};

// In-process delivery between the services of one composed lockstep process (see
// docs/ARCHITECTURE.md, "Composed"), as ROS 2's intra-process communication does over its
// middleware. Fast DDS delivers in-process through its whole reliable protocol (history, a
// heartbeat and an acknowledgement per sample, a copy and a deserialisation per reader): about 10
// us of CPU per sample and reader, 180 deliveries a tick with ten vehicles. On a topic the bus
// carries, a writer hands each sample to the readers of the process itself, in its own thread (as
// Fast DDS does there too), and writes it to DDS only when a reader outside the process matched
// (a viewer, an observer); a reader of such a topic has no DDS reader. The process decides which
// topics (table::in_process_topics()) and when (every role of the run hosted, lockstep, no DDS
// Security); the samples, their order and every count stay those of DDS.
class LocalBus {
 public:
  // Hands `sample` (a const Msg*) to `reader` (its Reader<Msg>), naming its writer.
  using Deliver = void (*)(void* reader, const void* sample, const Origin& from);

  // One topic: its readers in the process, and how many writers it has there.
  class Line {
   public:
    void attach(void* reader, Deliver deliver, Waker* waker);
    void detach(void* reader);
    void add_writer(Waker* waker);
    void remove_writer(Waker* waker);
    int readers() const;
    int writers() const;
    // To every reader, in the writer's thread; a reader is never detached while it runs.
    void deliver(const void* sample, const Origin& from) const {
      std::shared_lock<std::shared_mutex> lock(mutex_);
      for (const Sink& s : sinks_) s.deliver(s.reader, sample, from);
    }
    const std::type_info* type = nullptr;  // of the first port that took this line

   private:
    struct Sink {
      void* reader;
      Deliver deliver;
      Waker* waker;  // of the reader's service
    };
    // Wakes every port's service: readiness waits for these counts as for DDS matches.
    void wake_all(std::unique_lock<std::shared_mutex>& lock);
    mutable std::shared_mutex mutex_;
    std::vector<Sink> sinks_;
    std::vector<Waker*> writer_wakers_;  // one per writer, of its service
  };

  explicit LocalBus(const std::vector<std::string>& topics);
  // The line of `topic` for a port of type Msg, or nullptr when the bus does not carry it.
  template <typename Msg>
  Line* line(const std::string& topic) {
    auto it = lines_.find(topic);
    if (it == lines_.end()) return nullptr;
    Line* l = it->second.get();
    std::lock_guard<std::mutex> lock(types_mutex_);
    if (l->type == nullptr) l->type = &typeid(Msg);
    if (*l->type != typeid(Msg)) {
      throw std::logic_error("in-process topic " + topic + ": ports of two types (" +
                             l->type->name() + ", " + typeid(Msg).name() + ")");
    }
    return l;
  }

 private:
  std::map<std::string, std::unique_ptr<Line>> lines_;  // fixed at construction
  std::mutex types_mutex_;
};

class Participant {
 public:
  // Loads the XML profiles (once per file) and joins `domain` with the participant profile
  // `profile` of that file. Its publisher and subscriber join `partitions` (none: the default
  // partition only).
  // `local`: the in-process bus its readers and writers use for the topics it carries (none:
  // DDS for every topic).
  Participant(int domain, const std::string& name, const std::string& qos_file,
              const std::string& profile = "uav_participant",
              const std::vector<std::string>& partitions = {}, LocalBus* local = nullptr);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  // The topic `name` of Msg's type (its own topic, unless the type has several, as the acks).
  template <typename Msg>
  fdds::Topic* topic(const std::string& name = Topic<Msg>::kName) {
    auto it = topics_.find(name);
    if (it != topics_.end()) return it->second;
    // Registered once per participant whatever the topic: its log lines name the type's family.
    fdds::TypeSupport type(new typename Topic<Msg>::PubSub(name_, Topic<Msg>::kName));
    if (participant_->find_type(type.get_type_name()).empty()) type.register_type(participant_);
    fdds::Topic* t =
        participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) throw DdsError("cannot create topic " + name);
    topics_[name] = t;
    return t;
  }

  fdds::DomainParticipant* get() { return participant_; }
  // This participant's origin: what readers of its writers' samples see (origin_of).
  Origin origin() const;
  fdds::Publisher* publisher() { return publisher_; }
  fdds::Subscriber* subscriber() { return subscriber_; }
  const std::string& name() const { return name_; }
  Waker& waker() { return waker_; }
  LocalBus* local_bus() const { return local_; }

  // The writer or reader profile this participant uses for the profile `name`: over hosts
  // (participant profile uav_participant_hosts) `name`_hosts where the file has one (control,
  // watched and telemetry: repairs tuned for a lossy link), else `name`.
  std::string writer_profile(const std::string& name) const;
  std::string reader_profile(const std::string& name) const;

 private:
  void close();
  std::string name_;
  std::string variant_;  // "_hosts" over hosts, else empty
  Waker waker_;
  LocalBus* local_ = nullptr;
  // Logs the participants DDS Security refuses (dds.cpp); unset before the participant goes.
  std::unique_ptr<fdds::DomainParticipantListener> listener_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, fdds::Topic*> topics_;
};

// A typed writer with its QoS from the named profile, on Msg's topic or on `topic`.
template <typename Msg>
class Writer : public fdds::DataWriterListener {
 public:
  Writer(Participant& p, const std::string& profile, const std::string& topic = Topic<Msg>::kName)
      : participant_(p), topic_(topic), origin_(p.origin()) {
    const std::string used = p.writer_profile(profile);
    writer_ = p.publisher()->create_datawriter_with_profile(p.topic<Msg>(topic_), used, this);
    if (writer_ == nullptr) {
      throw DdsError(p.name() + ": cannot create a writer on " + topic_ + " with QoS profile '" +
                     used + "' (missing profile, or not permitted)");
    }
    if (p.local_bus() != nullptr) line_ = p.local_bus()->line<Msg>(topic_);
    if (line_ != nullptr) line_->add_writer(&p.waker());
  }
  ~Writer() override {
    if (line_ != nullptr) line_->remove_writer(&participant_.waker());
    if (writer_ != nullptr) {
      writer_->set_listener(nullptr);
      participant_.publisher()->delete_datawriter(writer_);
    }
  }
  // Readiness waits for writers to match their readers too: wake it.
  void on_publication_matched(fdds::DataWriter*, const fdds::PublicationMatchedStatus& s) override {
    dds_readers_.store(s.current_count);
    participant_.waker().notify();
  }
  // Incompatible QoS is reported, not left as a silent non-match.
  void on_offered_incompatible_qos(fdds::DataWriter*,
                                   const fdds::OfferedIncompatibleQosStatus& s) override {
    log_qos_event(
        participant_.name(), topic_.c_str(),
        "a reader requests incompatible QoS (policy id " + std::to_string(s.last_policy_id) + ")");
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  void write(Msg& sample) {
    if (line_ != nullptr) {
      // In-process readers first; DDS only for the readers outside the process.
      line_->deliver(&sample, origin_);
      if (dds_readers_.load() == 0) {
        ++written_;
        return;
      }
    }
    if (!writer_->write(&sample)) {
      throw DdsError(participant_.name() + ": write on " + topic_ + " failed");
    }
    ++written_;
  }
  std::uint64_t written() const { return written_; }
  // Its readers: over DDS, and in the process (LocalBus).
  int matched() const { return dds_matched() + (line_ != nullptr ? line_->readers() : 0); }
  // Blocks until every matched reliable reader acknowledged what was written.
  bool flush(double timeout_s) {
    const auto sec = static_cast<std::int32_t>(timeout_s);
    const auto nsec = static_cast<std::uint32_t>((timeout_s - sec) * 1e9);
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(sec, nsec)) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  const char* topic_name() const { return topic_.c_str(); }

 private:
  int dds_matched() const {
    fdds::PublicationMatchedStatus s;
    writer_->get_publication_matched_status(s);
    return s.current_count;
  }
  Participant& participant_;
  std::string topic_;
  Origin origin_;                   // this participant's, for in-process readers
  LocalBus::Line* line_ = nullptr;  // the in-process readers of the topic, if carried
  // Its DDS readers, as the match callback last told: what write() asks of a carried topic,
  // without querying the status each sample.
  std::atomic<int> dds_readers_{0};
  fdds::DataWriter* writer_ = nullptr;
  std::uint64_t written_ = 0;
};

// Whether a message type carries a tick and a vehicle (Reader takes those in their writer's
// order).
template <class M, class = void>
struct TickedPerVehicle : std::false_type {};
template <class M>
struct TickedPerVehicle<M, std::void_t<decltype(std::declval<const M&>().tick()),
                                       decltype(std::declval<const M&>().vehicle_id())>>
    : std::true_type {};

// A typed reader: its listener takes every sample into an inbox (or hands it to a callback)
// and wakes the wait loop.
//
// Superseded samples: a sample of the inbox that the service never took because a newer one
// took its place first (latest() and take_newest() hand out the newest, take_tick() skips the
// older ticks, a full inbox drops its oldest). A realtime service reading "newest" never sees
// those, by design; superseded() counts them so a run can tell them from samples lost.
template <typename Msg>
class Reader : public fdds::DataReaderListener {
 public:
  // The callback runs in the listener thread; callback_origin() there names the sample's writer.
  using Callback = std::function<void(const Msg&)>;
  // Sees every accepted sample first; returning false keeps it out of the inbox.
  using Filter = std::function<bool(const Msg&)>;
  // Whether a sample wakes the service's wait loop (none: every sample does).
  using Wake = std::function<bool(const Msg&)>;

  // On Msg's topic, or on `topic` (a type of several topics: the acks). A `keyed` reader keeps an
  // inbox per vehicle_id (each of the calls below names the vehicle); any other, one inbox, and
  // the calls' vehicle is ignored.
  Reader(Participant& p, const std::string& profile, Callback callback = nullptr,
         std::size_t inbox_depth = 64, Filter filter = nullptr,
         const std::string& topic = Topic<Msg>::kName, bool keyed = false, Wake wake = nullptr)
      : participant_(p),
        topic_(topic),
        callback_(std::move(callback)),
        filter_(std::move(filter)),
        wake_(std::move(wake)),
        depth_(inbox_depth),
        keyed_(keyed) {
    if (p.local_bus() != nullptr) line_ = p.local_bus()->line<Msg>(topic_);
    if (line_ != nullptr) {
      line_->attach(this, &Reader::deliver_local, &p.waker());
      return;
    }
    const std::string used = p.reader_profile(profile);
    reader_ = p.subscriber()->create_datareader_with_profile(p.topic<Msg>(topic_), used, this);
    if (reader_ == nullptr) {
      throw DdsError(p.name() + ": cannot create a reader on " + topic_ + " with QoS profile '" +
                     used + "'");
    }
  }
  ~Reader() override {
    if (line_ != nullptr) line_->detach(this);
    if (reader_ != nullptr) {
      reader_->set_listener(nullptr);
      participant_.subscriber()->delete_datareader(reader_);
    }
  }
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  void on_data_available(fdds::DataReader* reader) override {
    Msg sample;
    fdds::SampleInfo info;
    bool any = false;
    if constexpr (TickedPerVehicle<Msg>::value) {
      // Samples that waited (a reader fallen behind) are taken instance by instance, vehicle by
      // vehicle; their writer wrote them tick by tick, each tick's vehicles in order. Taken in
      // that order again, a sample's place among the others does not depend on how late this
      // reader was: a lockstep recording is the same however slow its recorder.
      std::vector<std::pair<Msg, Origin>> batch;
      while (reader->take_next_sample(&sample, &info) == ReturnCode::RETCODE_OK) {
        if (info.valid_data) batch.emplace_back(sample, origin_of(info));
      }
      std::stable_sort(batch.begin(), batch.end(), [](const auto& a, const auto& b) {
        return std::make_pair(a.first.tick(), a.first.vehicle_id()) <
               std::make_pair(b.first.tick(), b.first.vehicle_id());
      });
      for (const auto& [m, origin] : batch) any = accept(m, origin) || any;
    } else {
      while (reader->take_next_sample(&sample, &info) == ReturnCode::RETCODE_OK) {
        if (!info.valid_data) continue;
        any = accept(sample, origin_of(info)) || any;
      }
    }
    if (any) participant_.waker().notify();
  }
  void on_subscription_matched(fdds::DataReader*, const fdds::SubscriptionMatchedStatus&) override {
    participant_.waker().notify();
  }
  // Realtime watch (profile "watched"): a late or silent writer is reported in the log and
  // wakes the wait loop; the failsafe itself acts on the age of the newest sample.
  void on_requested_deadline_missed(fdds::DataReader*,
                                    const fdds::RequestedDeadlineMissedStatus& s) override {
    if (s.total_count_change > 0 && deadline_log_.due()) {
      log_qos_event(participant_.name(), topic_.c_str(),
                    "deadline missed (" + std::to_string(s.total_count) + " so far)");
    }
    participant_.waker().notify();
  }
  void on_liveliness_changed(fdds::DataReader*, const fdds::LivelinessChangedStatus& s) override {
    if (s.not_alive_count_change > 0) {
      log_qos_event(participant_.name(), topic_.c_str(),
                    "liveliness lost: its writer stopped asserting (dead or hung)");
    } else if (s.alive_count_change > 0 && s.alive_count > 0) {
      log_qos_event(participant_.name(), topic_.c_str(), "writer alive");
    }
    participant_.waker().notify();
  }
  void on_requested_incompatible_qos(fdds::DataReader*,
                                     const fdds::RequestedIncompatibleQosStatus& s) override {
    log_qos_event(
        participant_.name(), topic_.c_str(),
        "a writer offers incompatible QoS (policy id " + std::to_string(s.last_policy_id) + ")");
  }

  // Its writers: over DDS, or, on a topic the process carries itself, in the process.
  int matched() const {
    if (line_ != nullptr) return line_->writers();
    fdds::SubscriptionMatchedStatus s;
    reader_->get_subscription_matched_status(s);
    return s.current_count;
  }
  // The newest sample of `vehicle`, if any (it stays in the inbox; the ones before it not taken
  // yet are superseded).
  std::optional<Msg> latest(std::uint32_t vehicle = 0) {
    std::lock_guard<std::mutex> lock(mutex_);
    Inbox& box = inbox(vehicle);
    if (box.samples.empty()) return std::nullopt;
    hand_newest(box);
    return box.samples.back().second;
  }
  // The newest sample of `vehicle`, emptying its inbox (the ones before it not taken yet are
  // superseded).
  std::optional<Msg> take_newest(std::uint32_t vehicle = 0) {
    std::lock_guard<std::mutex> lock(mutex_);
    Inbox& box = inbox(vehicle);
    if (box.samples.empty()) return std::nullopt;
    hand_newest(box);
    Msg m = box.samples.back().second;
    box.samples.clear();
    return m;
  }
  // The sample of `vehicle` whose tick is `tick`, dropping every older one (superseded, unless
  // taken before).
  std::optional<Msg> take_tick(std::int64_t tick, std::uint32_t vehicle = 0) {
    std::lock_guard<std::mutex> lock(mutex_);
    Inbox& box = inbox(vehicle);
    auto& q = box.samples;
    while (!q.empty() && q.front().second.tick() < tick) {
      if (q.front().first > box.handed) ++superseded_;
      q.pop_front();
    }
    if (q.empty() || q.front().second.tick() != tick) return std::nullopt;
    box.handed = std::max(box.handed, q.front().first);
    Msg m = q.front().second;
    q.pop_front();
    return m;
  }
  // Every sample received so far, oldest first (per vehicle, in vehicle_id order), emptying the
  // inbox.
  std::vector<Msg> take_all() {
    std::lock_guard<std::mutex> lock(mutex_);
    std::vector<Msg> out;
    for (auto& [id, box] : inboxes_) {
      (void)id;
      for (const auto& held : box.samples) out.push_back(held.second);
      if (!box.samples.empty()) box.handed = std::max(box.handed, box.samples.back().first);
      box.samples.clear();
    }
    return out;
  }
  // Samples of the inbox replaced by a newer one before this service took them (see above).
  std::uint64_t superseded() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return superseded_;
  }
  std::uint64_t received() const { return received_; }
  std::uint64_t refused() const { return refused_; }
  const char* topic_name() const { return topic_.c_str(); }

 private:
  // One sample, from DDS or from a writer of the process: validated, counted, then to the
  // callback or the inbox. True when it wakes the service's wait loop.
  bool accept(const Msg& sample, const Origin& from) {
    if (const std::string why = validate::invalid_reason(sample, topic_); !why.empty()) {
      refuse(why);
      return false;
    }
    const bool wakes = !wake_ || wake_(sample);
    ++received_;
    if (filter_ && !filter_(sample)) return wakes;
    if (callback_) {
      // A handler's exception must not reach the writer: in one process, the listener runs in
      // the writing service's thread.
      try {
        const CallbackOrigin origin(from);
        callback_(sample);
      } catch (const std::exception& e) {
        participant_.waker().fail("handling " + topic_ + ": " + e.what());
      } catch (...) {
        participant_.waker().fail("handling " + topic_ +
                                  ": an exception that is not a std::exception");
      }
    } else {
      std::lock_guard<std::mutex> lock(mutex_);
      Inbox& box = inbox(keyed_ ? sample.vehicle_id() : 0);
      box.samples.push_back({++arrived_, sample});
      if (box.samples.size() > depth_) {
        if (box.samples.front().first > box.handed) ++superseded_;  // dropped, never taken
        box.samples.pop_front();
      }
    }
    return wakes;
  }
  // One sample at a time, whichever writer's thread it comes from, as DDS calls a listener.
  static void deliver_local(void* reader, const void* sample, const Origin& from) {
    auto* self = static_cast<Reader*>(reader);
    bool wakes = false;
    {
      std::lock_guard<std::mutex> lock(self->local_mutex_);
      wakes = self->accept(*static_cast<const Msg*>(sample), from);
    }
    if (wakes) self->participant_.waker().notify();
  }
  // Counts a refused sample; logs at most once per second, with the count since the last log.
  void refuse(const std::string& why) {
    ++refused_;
    ++refused_since_log_;
    const auto now = std::chrono::steady_clock::now();
    if (now - last_refusal_log_ >= std::chrono::seconds(1)) {
      log_refusal(participant_.name(), topic_.c_str(), refused_since_log_, why);
      refused_since_log_ = 0;
      last_refusal_log_ = now;
    }
  }
  // The inbox: each sample with its arrival number (1, 2, ...); `handed` is the newest number
  // handed to the service, so a sample numbered above it has not been taken.
  struct Inbox {
    std::deque<std::pair<std::uint64_t, Msg>> samples;
    std::uint64_t handed = 0;
  };
  // The inbox of `vehicle` (of every sample, unless keyed). Called with mutex_ held.
  Inbox& inbox(std::uint32_t vehicle) { return inboxes_[keyed_ ? vehicle : 0]; }
  // Hands out the newest sample of `box`: those after the last one handed out and before it
  // were never taken. Called with mutex_ held, the inbox not empty.
  void hand_newest(Inbox& box) {
    auto& q = box.samples;
    for (auto it = q.rbegin() + 1; it != q.rend() && it->first > box.handed; ++it) {
      ++superseded_;
    }
    box.handed = std::max(box.handed, q.back().first);
  }
  using ReturnCode = eprosima::fastrtps::types::ReturnCode_t;
  Participant& participant_;
  std::string topic_;
  Callback callback_;
  Filter filter_;
  Wake wake_;
  std::size_t depth_;
  bool keyed_;
  LocalBus::Line* line_ = nullptr;  // a topic the process carries: no DDS reader
  std::mutex local_mutex_;          // held while a writer of the process delivers
  fdds::DataReader* reader_ = nullptr;
  mutable std::mutex mutex_;
  std::map<std::uint32_t, Inbox> inboxes_;  // by vehicle_id (keyed), else one
  std::uint64_t arrived_ = 0;
  std::uint64_t superseded_ = 0;
  std::uint64_t received_ = 0;
  std::uint64_t refused_ = 0;
  std::uint64_t refused_since_log_ = 0;
  std::chrono::steady_clock::time_point last_refusal_log_{};
  OncePerSecond deadline_log_;
};

// Default QoS file: share/uav-follow/qos/profiles.xml next to the executable's bin directory.
std::string default_qos_file();

// The environment variable of Fast DDS that names the discovery servers (`ADDR:PORT`, several
// separated by ';', each in the position of its server id). Fast DDS itself makes a participant
// whose profile discovers SIMPLE a client of those servers.
inline constexpr const char* kDiscoveryServerEnv = "ROS_DISCOVERY_SERVER";

// The participant profile of a service in a run of this mode. With ROS_DISCOVERY_SERVER set,
// the run may be spread over hosts: kHostsParticipantProfile, UDPv4 only in both modes (shared
// memory cannot cross hosts), discovery traffic unicast only (no multicast: the servers carry
// it), and its writers and readers take the *_hosts variants of their profiles where there are
// (Participant::writer_profile). Else "uav_participant_lockstep" (shared memory, UDPv4 beside
// it) in lockstep and "uav_participant" (UDPv4) in realtime.
inline constexpr const char* kHostsParticipantProfile = "uav_participant_hosts";
std::string participant_profile(bool lockstep);

// The DDS partitions of a run: {"uav/RUN_ID"}, or, with no run id, the default partition. A
// passive listener (viewer, probe) without a run id also joins every run's ("uav/*").
std::vector<std::string> run_partitions(const std::string& run_id, bool every_run);

}  // namespace uav::dds
