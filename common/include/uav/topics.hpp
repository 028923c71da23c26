// The topic table of DESIGN.md: each message type with its topic name. Included by nodes only
// (it pulls in the generated type support).
#pragma once

#include <uav_msgs/uav_msgsPubSubTypes.h>

namespace uav {

// The generated type support, made safe for untrusted bytes: the generated deserialize() lets
// Fast CDR exceptions (a bad encapsulation, a sequence longer than its bound) escape, and in a
// reader they would reach Fast DDS's receive thread and end the process. Here a malformed
// payload is just a sample that does not decode. (Found by the fuzz target tests/fuzz/fuzz_idl.)
template <typename Generated>
class SafeType : public Generated {
 public:
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    try {
      return Generated::deserialize(payload, data);
    } catch (...) {
      return false;
    }
  }
};

template <typename Msg>
struct Topic;

#define UAV_TOPIC(MSG, NAME)                       \
  template <>                                      \
  struct Topic<msg::MSG> {                         \
    using PubSub = SafeType<msg::MSG##PubSubType>; \
    static constexpr const char* kName = NAME;     \
  }

UAV_TOPIC(SimClock, "sim/clock");
UAV_TOPIC(VehicleState, "vehicle/state");
UAV_TOPIC(SimEvent, "sim/events");
UAV_TOPIC(LockstepAck, "sim/ack");
UAV_TOPIC(OctomapMsg, "world/octomap");
UAV_TOPIC(Proximity, "sensors/proximity");
UAV_TOPIC(TargetPath, "target/path");
UAV_TOPIC(TargetState, "target/state");
UAV_TOPIC(AvoidanceCommand, "avoidance/command");
UAV_TOPIC(MotorCommand, "control/motors");
UAV_TOPIC(ControlDebug, "control/debug");
UAV_TOPIC(ControlStatus, "control/status");

#undef UAV_TOPIC

}  // namespace uav
