// Fuzz target: decoding every IDL type from untrusted bytes, as a DataReader would. The first
// byte picks the type, the rest is the serialized payload (CDR with its encapsulation). A
// decoded sample is then checked by the readers' validation and serialized again: none of it
// may crash, whatever the bytes.
#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "uav/topics.hpp"
#include "uav/validate.hpp"

namespace {

template <typename Msg>
void decode(const std::uint8_t* data, std::size_t size) {
  static typename uav::Topic<Msg>::PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  if (size > 0) std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  Msg sample;
  if (!type.deserialize(&payload, &sample)) return;
  (void)uav::validate::invalid_reason(sample);
  eprosima::fastrtps::rtps::SerializedPayload_t again(type.getSerializedSizeProvider(&sample)());
  type.serialize(&sample, &again);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t which = data[0] % 12;
  ++data;
  --size;
  namespace m = uav::msg;
  switch (which) {
    case 0:
      decode<m::SimClock>(data, size);
      break;
    case 1:
      decode<m::VehicleState>(data, size);
      break;
    case 2:
      decode<m::SimEvent>(data, size);
      break;
    case 3:
      decode<m::LockstepAck>(data, size);
      break;
    case 4:
      decode<m::OctomapMsg>(data, size);
      break;
    case 5:
      decode<m::Proximity>(data, size);
      break;
    case 6:
      decode<m::TargetPath>(data, size);
      break;
    case 7:
      decode<m::TargetState>(data, size);
      break;
    case 8:
      decode<m::AvoidanceCommand>(data, size);
      break;
    case 9:
      decode<m::MotorCommand>(data, size);
      break;
    case 10:
      decode<m::ControlDebug>(data, size);
      break;
    default:
      decode<m::ControlStatus>(data, size);
      break;
  }
  return 0;
}
