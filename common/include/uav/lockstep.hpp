// The lockstep protocol (DESIGN.md "Time"), the same for every service:
//  - readiness: a service answers tick -1 on sim/ack once each of its readers has matched the
//    writer of its topic and each of its writers has matched every reader the run names (the
//    topology below); dynamics starts tick 0 only when every service answered -1 and its own
//    endpoints are matched, so no sample of tick 0 can be missed.
//  - tick k: dynamics publishes sim/clock(k) and vehicle/state(k). Each service reads those of
//    tick k and the other services' outputs of tick k-1 (one tick of latency, as real sensors
//    and links have), writes its outputs tagged k, then answers k on sim/ack. Dynamics waits
//    for every answer and control/motors(k), then integrates to k+1. The critical path is two
//    hops (dynamics -> controller -> dynamics) and the run is deterministic.
//  - end: after the last tick dynamics publishes sim/clock with end_of_run; every service
//    flushes its writers (reliable acknowledgement) and exits 0.
// In realtime mode only readiness applies; services use the newest sample of each input.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "uav/dds.hpp"
#include "uav/scenario.hpp"

namespace uav::lockstep {

// Roles that answer every tick (the recorder listens only and is not on the critical path).
bool answers_ticks(const std::string& role);

// How many readers of `topic` the run's services have (DESIGN.md's topic table). Latched topics
// are not part of readiness: transient-local durability hands them to late joiners.
int expected_readers(const std::string& topic, const ServicesConfig& services);
// Whether the writer role of `topic` is part of the run.
bool topic_written(const std::string& topic, const ServicesConfig& services);

// Collects the matched-endpoint conditions of one service and waits for all of them.
class Readiness {
 public:
  Readiness(std::string service, const ServicesConfig& services)
      : service_(std::move(service)), services_(services) {}

  template <typename Msg>
  void reader(const dds::Reader<Msg>& r) {
    const std::string topic = r.topic_name();
    if (!topic_written(topic, services_)) return;
    add(topic + " reader", 1, [&r] { return r.matched(); });
  }
  template <typename Msg>
  void writer(const dds::Writer<Msg>& w) {
    const std::string topic = w.topic_name();
    const int n = expected_readers(topic, services_);
    if (n == 0) return;
    add(topic + " writer", n, [&w] { return w.matched(); });
  }
  void add(const std::string& what, int expected, std::function<int()> matched);

  // Throws a DdsError naming every unmatched endpoint if the timeout passes.
  void wait(double timeout_s) const;

 private:
  struct Condition {
    std::string what;
    int expected;
    std::function<int()> matched;
  };
  std::string service_;
  const ServicesConfig& services_;
  std::vector<Condition> conditions_;
};

// A service's side of the barrier.
class Acknowledger {
 public:
  Acknowledger(dds::Participant& p, const std::string& role, std::uint32_t vehicle_id);
  void send(std::int64_t tick);
  const dds::Writer<msg::LockstepAck>& writer() const { return writer_; }
  dds::Writer<msg::LockstepAck>& writer() { return writer_; }

 private:
  std::string role_;
  std::uint32_t vehicle_id_;
  dds::Writer<msg::LockstepAck> writer_;
};

}  // namespace uav::lockstep

namespace uav::lockstep {

void write_counts(const std::string& out_dir, const std::string& role,
                  const std::vector<std::pair<std::string, std::uint64_t>>& counts);

// The end of a service's run: waits until every matched reader acknowledged what each writer
// wrote, so the recorder has every sample before this process exits; then appends the number of
// samples each writer wrote to RUN_DIR/counts/ROLE.txt ("topic count" lines, one block per
// process, so a restarted service adds its own), which the recorder compares with what it
// received.
template <typename... W>
void finish(const std::string& out_dir, const std::string& role, double timeout_s, W&... writers) {
  (writers.flush(timeout_s), ...);
  std::vector<std::pair<std::string, std::uint64_t>> counts;
  (counts.emplace_back(writers.topic_name(), writers.written()), ...);
  write_counts(out_dir, role, counts);
}

// Lockstep input of tick `tick` from another service: keeps it in `last` (taking it from the
// reader unless it is there already) and says whether it has arrived.
template <typename Msg>
bool take_input(dds::Reader<Msg>& reader, std::optional<Msg>& last, std::int64_t tick) {
  if (last && last->tick() == tick) return true;
  if (auto m = reader.take_tick(tick)) last = m;
  return last && last->tick() == tick;
}

// True once a sim/clock sample in `samples` marks the end of the run.
template <typename Clock>
bool has_end_marker(const std::vector<Clock>& samples) {
  for (const auto& c : samples) {
    if (c.end_of_run()) return true;
  }
  return false;
}

}  // namespace uav::lockstep
