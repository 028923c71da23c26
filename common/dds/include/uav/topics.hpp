// Each message type with its topic name (the names and QoS are in uav/topic_table.hpp; a unit
// test checks every type here against that table). DDS side only: it pulls in the generated type
// support.
#pragma once

#include <uav_msgs/uav_msgsPubSubTypes.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>
#include <uav_msgs/type_hashes.hpp>

namespace uav {

// The generated type support, made safe for untrusted bytes: the generated deserialize() lets
// Fast CDR exceptions (a bad encapsulation, a sequence longer than its bound) escape, and in a
// reader they would reach Fast DDS's receive thread and end the process. Here a malformed
// payload is a sample that does not decode: counted, and logged at most once a second naming the
// topic and type, since Fast DDS drops it silently. (Found by the fuzz target tests/fuzz/fuzz_idl.)
template <typename Generated>
class SafeType : public Generated {
 public:
  // `owner` and `topic` name the log lines; an empty owner logs nothing.
  explicit SafeType(std::string owner = {}, std::string topic = {})
      : owner_(std::move(owner)), topic_(std::move(topic)) {}

  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    bool ok = false;
    try {
      ok = Generated::deserialize(payload, data);
    } catch (...) {
      ok = false;
    }
    if (!ok) undecodable();
    return ok;
  }
  std::uint64_t undecodable_count() const { return undecodable_.load(); }

 private:
  void undecodable() {
    const std::uint64_t n = ++undecodable_;
    if (owner_.empty()) return;
    std::lock_guard<std::mutex> lock(log_mutex_);
    const auto now = std::chrono::steady_clock::now();
    if (n > 1 && now - last_log_ < std::chrono::seconds(1)) return;
    last_log_ = now;
    std::fprintf(stderr,
                 "%s: %llu undecodable sample(s) on %s (type %s) so far: the writer's type or "
                 "encoding differs from idl/uav_msgs.idl in XCDR1\n",
                 owner_.c_str(), static_cast<unsigned long long>(n), topic_.c_str(),
                 this->getName());
  }
  std::string owner_, topic_;
  std::atomic<std::uint64_t> undecodable_{0};
  std::mutex log_mutex_;
  std::chrono::steady_clock::time_point last_log_{};
};

template <typename Msg>
struct Topic;

#define UAV_TOPIC(MSG, NAME)                                \
  template <>                                               \
  struct Topic<msg::MSG> {                                  \
    using PubSub = SafeType<msg::MSG##PubSubType>;          \
    static constexpr const char* kName = NAME;              \
    static constexpr const char* kType = "uav::msg::" #MSG; \
  }

UAV_TOPIC(SimClock, "sim/clock");
UAV_TOPIC(SimEnd, "sim/end");
UAV_TOPIC(VehicleState, "vehicle/state");
UAV_TOPIC(SimEvent, "sim/events");
// The family of the ack topics: each role answers on its own, sim/ack/ROLE (table::ack_topic);
// no topic has this name itself, so an ack port always names its topic.
UAV_TOPIC(LockstepAck, "sim/ack");
UAV_TOPIC(ServiceHello, "sim/hello");
UAV_TOPIC(OctomapMsg, "world/octomap");
UAV_TOPIC(Proximity, "sensors/proximity");
UAV_TOPIC(TargetPath, "target/path");
UAV_TOPIC(TargetState, "target/state");
UAV_TOPIC(AvoidanceCommand, "avoidance/command");
UAV_TOPIC(MotorCommand, "control/motors");
UAV_TOPIC(ControlDebug, "control/debug");
UAV_TOPIC(ControlStatus, "control/status");
UAV_TOPIC(ImuSample, "sensors/imu");
UAV_TOPIC(PositionFix, "sensors/position");
UAV_TOPIC(AltimeterSample, "sensors/altimeter");
UAV_TOPIC(WindState, "world/wind");
UAV_TOPIC(VehicleEstimate, "vehicle/estimate");
UAV_TOPIC(TargetDetections, "sensors/detections");
UAV_TOPIC(TargetTrack, "target/estimate");
UAV_TOPIC(WalkerStates, "world/walkers");

#undef UAV_TOPIC

}  // namespace uav
