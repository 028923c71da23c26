// The DDS side's own checks: the message types against the topic table, the refusal of bad
// values, and the logging of payloads that do not decode.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <future>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "uav/service.hpp"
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
  expect_in_table<msg::SimEnd>(seen);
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
  for (const auto& row : table::topics())
    EXPECT_EQ(seen.count(std::string(row.name)), 1u) << row.name;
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

// Two services of the skeleton in one process: a minimal master (the dynamics role) and a ticking
// service (the controller role) that answers each tick with a motor command.
class Master final : public service::Service {
 public:
  Master(const ServiceOptions& o, int ticks)
      : Service("dynamics", o, service::Kind::kMaster), ticks_(ticks) {}
  std::vector<std::int64_t> commands;

 private:
  int loop() override {
    const auto acked = [this](std::int64_t k) {
      std::lock_guard<std::mutex> lock(mutex_);
      return answered_ >= k;
    };
    if (!wait([&] { return acked(-1); }, 10.0)) return 1;
    for (int k = 0; k < ticks_; ++k) {
      msg::VehicleState v;
      v.vehicle_id(vehicle_id());
      v.tick(k);
      v.time_s(0.01 * k);
      state_.write(v);
      msg::SimClock c;
      c.vehicle_id(vehicle_id());
      c.tick(k);
      c.time_s(0.01 * k);
      c.dt_s(0.01);
      c.lockstep(true);
      clock_.write(c);
      std::optional<msg::MotorCommand> m;
      const bool ok = wait(
          [&] {
            if (!m) m = motors_.reader().take_tick(k);
            return m.has_value() && acked(k);
          },
          10.0);
      if (!ok) return 1;
      commands.push_back(m->tick());
    }
    msg::SimClock end;
    end.vehicle_id(vehicle_id());
    end.tick(ticks_);
    end.time_s(0.01 * ticks_);
    end.dt_s(0.01);
    end.lockstep(true);
    end.end_of_run(true);
    clock_.write(end);
    msg::SimEnd e;
    e.vehicle_id(vehicle_id());
    e.tick(ticks_);
    e.time_s(0.01 * ticks_);
    e.reason("completed");
    end_.write(e);
    return 0;
  }

  int ticks_;
  std::mutex mutex_;
  std::int64_t answered_ = -2;
  service::Output<msg::SimClock>& clock_ = output<msg::SimClock>();
  service::Output<msg::VehicleState>& state_ = output<msg::VehicleState>();
  service::Output<msg::SimEnd>& end_ = output<msg::SimEnd>();
  service::Input<msg::MotorCommand>& motors_ = input<msg::MotorCommand>(service::Tick::kCurrent);
  service::Input<msg::LockstepAck>& acks_ =
      input<msg::LockstepAck>([this](const msg::LockstepAck& a) {
        std::lock_guard<std::mutex> lock(mutex_);
        answered_ = std::max<std::int64_t>(answered_, a.tick());
      });
};

class Echo final : public service::Service {
 public:
  explicit Echo(const ServiceOptions& o) : Service("controller", o, service::Kind::kTicking) {}
  std::vector<std::int64_t> steps;

 private:
  void step(const service::TickInfo& t) override {
    steps.push_back(t.tick);
    msg::MotorCommand m;
    m.vehicle_id(vehicle_id());
    m.tick(state_->tick());
    m.time_s(t.time_s);
    motors_.write(m);
  }
  service::Input<msg::VehicleState>& state_ = input<msg::VehicleState>(service::Tick::kCurrent);
  service::Output<msg::MotorCommand>& motors_ = output<msg::MotorCommand>();
};

TEST(Service, TwoServicesInOneProcessRunALockstepFromTheirHellos) {
  // GIVEN a run of two roles in one process (no process-wide state), on a domain of its own
  ServiceOptions o;
  o.domain = 201;
  o.qos_file = dds::default_qos_file();
  o.scenario.services.executables = {{"dynamics", "test"}, {"controller", "test"}};
  o.scenario.run.ready_timeout_s = 20.0;
  Master master(o, 50);
  Echo echo(o);
  // WHEN both run: readiness comes from their hellos alone (nothing lists who reads what)
  int master_code = -1, echo_code = -1;
  std::thread a([&] { master_code = master.run(); });
  auto b = std::async(std::launch::async, [&] { echo_code = echo.run(); });
  a.join();
  // Never hang the test: a failed master, or an end the service misses, stops it.
  if (master_code != 0 || b.wait_for(std::chrono::seconds(20)) != std::future_status::ready) {
    echo.request_stop();
  }
  b.get();
  // THEN every tick ran once, in order, and the master got every command of its tick
  EXPECT_EQ(master_code, 0);
  EXPECT_EQ(echo_code, 0);
  std::vector<std::int64_t> expected;
  for (int k = 0; k < 50; ++k) expected.push_back(k);
  EXPECT_EQ(echo.steps, expected);
  EXPECT_EQ(master.commands, expected);
  // and the ports it declared are what --ports shows, the skeleton's own included
  const std::string ports = echo.ports_table();
  EXPECT_NE(ports.find("reads vehicle/state uav::msg::VehicleState current required"),
            std::string::npos);
  EXPECT_NE(ports.find("writes sim/ack"), std::string::npos);
  EXPECT_NE(ports.find("reads sim/end uav::msg::SimEnd newest optional end of run"),
            std::string::npos);
}

}  // namespace
}  // namespace uav
