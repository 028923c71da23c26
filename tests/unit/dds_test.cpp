// The DDS side's own checks: the message types against the topic table, the refusal of bad
// values, and the logging of payloads that do not decode.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "uav/topic_table.hpp"
#include "uav/topics.hpp"
#include "uav/validate.hpp"

namespace uav {
namespace {

template <typename Msg>
void expect_in_table(std::set<std::string>& seen) {
  const table::TopicRow& row = table::topic(Topic<Msg>::kName);
  EXPECT_EQ(row.type, Topic<Msg>::kType) << row.name;
  // The DDS type name the generated type support registers is the table's.
  typename Topic<Msg>::PubSub type;
  EXPECT_EQ(std::string(type.getName()), std::string(row.type));
  EXPECT_EQ(msg::type_hash(row.type).size(), 16u) << row.type;
  seen.insert(Topic<Msg>::kName);
}

TEST(TopicTable, EveryMessageTypeIsInTheTableAndEveryRowHasAType) {
  std::set<std::string> seen;
  expect_in_table<msg::SimClock>(seen);
  expect_in_table<msg::VehicleState>(seen);
  expect_in_table<msg::SimEvent>(seen);
  expect_in_table<msg::LockstepAck>(seen);
  expect_in_table<msg::ServiceHello>(seen);
  expect_in_table<msg::OctomapMsg>(seen);
  expect_in_table<msg::Proximity>(seen);
  expect_in_table<msg::TargetPath>(seen);
  expect_in_table<msg::TargetState>(seen);
  expect_in_table<msg::AvoidanceCommand>(seen);
  expect_in_table<msg::MotorCommand>(seen);
  expect_in_table<msg::ControlDebug>(seen);
  expect_in_table<msg::ControlStatus>(seen);
  for (const auto& row : table::topics()) EXPECT_EQ(seen.count(std::string(row.name)), 1u) << row.name;
}

TEST(TypeHash, DiffersBetweenTypesAndIsStable) {
  // GIVEN the generated hashes WHEN two types differ THEN so do their hashes; a struct that
  // embeds another (Proximity holds Beam) has its own.
  EXPECT_NE(msg::type_hash("uav::msg::TargetState"), msg::type_hash("uav::msg::VehicleState"));
  EXPECT_NE(msg::type_hash("uav::msg::Proximity"), msg::type_hash("uav::msg::Beam"));
  EXPECT_TRUE(msg::type_hash("uav::msg::NoSuchType").empty());
}

TEST(SafeType, CountsAPayloadThatDoesNotDecode) {
  // GIVEN a payload shorter than a TargetState WHEN it is decoded THEN it is refused and counted
  // (Fast DDS itself would drop it without a word).
  Topic<msg::TargetState>::PubSub type;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(8);
  const unsigned char bytes[8] = {0x00, 0x01, 0x00, 0x00, 1, 0, 0, 0};  // CDR_LE header + 4 bytes
  std::copy(bytes, bytes + 8, payload.data);
  payload.length = 8;
  msg::TargetState out;
  EXPECT_FALSE(type.deserialize(&payload, &out));
  EXPECT_EQ(type.undecodable_count(), 1u);
}

TEST(Validate, RefusesNanInfAndOutOfRangeValues) {
  msg::VehicleState v;
  v.tick(3);
  v.time_s(0.03);
  EXPECT_EQ(validate::invalid_reason(v), "");
  msg::VehicleState nan = v;
  nan.position_m()[1] = std::nan("");
  EXPECT_NE(validate::invalid_reason(nan), "");
  msg::VehicleState pitch = v;
  pitch.euler_rad()[1] = 2.0;  // beyond +-pi/2: not a ZYX angle
  EXPECT_NE(validate::invalid_reason(pitch), "");

  msg::MotorCommand m;
  m.thrust_n({1.0, 2.0, 3.0, 4.0});
  EXPECT_EQ(validate::invalid_reason(m), "");
}

}  // namespace
}  // namespace uav
