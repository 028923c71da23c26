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

#include "uav/convert.hpp"
#include "uav/service.hpp"
#include "uav/topic_table.hpp"
#include "uav/topics.hpp"
#include "uav/validate.hpp"

namespace uav {
namespace {

// Msg's topics (its own, or those given: the acks) are rows of the table with Msg's type.
template <typename Msg>
void expect_in_table(std::set<std::string>& seen,
                     const std::vector<std::string>& names = {Topic<Msg>::kName}) {
  EXPECT_FALSE(names.empty()) << Topic<Msg>::kType;
  for (const std::string& name : names) {
    const table::TopicRow& row = table::topic(name);
    EXPECT_EQ(row.type, Topic<Msg>::kType) << row.name;
    // The DDS type name the generated type support registers is the table's.
    typename Topic<Msg>::PubSub type;
    EXPECT_EQ(std::string(type.getName()), std::string(row.type));
    EXPECT_EQ(msg::type_hash(row.type).size(), 16u) << row.type;
    seen.insert(name);
  }
}

TEST(TopicTable, EveryMessageTypeIsInTheTableAndEveryRowHasAType) {
  std::set<std::string> seen;
  expect_in_table<msg::SimClock>(seen);
  expect_in_table<msg::SimEnd>(seen);
  expect_in_table<msg::VehicleState>(seen);
  expect_in_table<msg::SimEvent>(seen);
  expect_in_table<msg::LockstepAck>(seen, table::ack_topics());
  expect_in_table<msg::ServiceHello>(seen);
  expect_in_table<msg::OctomapMsg>(seen);
  expect_in_table<msg::Proximity>(seen);
  expect_in_table<msg::TargetPath>(seen);
  expect_in_table<msg::TargetState>(seen);
  expect_in_table<msg::AvoidanceCommand>(seen);
  expect_in_table<msg::MotorCommand>(seen);
  expect_in_table<msg::ControlDebug>(seen);
  expect_in_table<msg::ControlStatus>(seen);
  expect_in_table<msg::ImuSample>(seen);
  expect_in_table<msg::PositionFix>(seen);
  expect_in_table<msg::AltimeterSample>(seen);
  expect_in_table<msg::WindState>(seen);
  expect_in_table<msg::VehicleEstimate>(seen);
  expect_in_table<msg::TargetDetections>(seen);
  expect_in_table<msg::TargetTrack>(seen);
  expect_in_table<msg::WalkerStates>(seen);
  for (const auto& row : table::topics())
    EXPECT_EQ(seen.count(std::string(row.name)), 1u) << row.name;
}

TEST(TopicTable, EveryRoleButTheMasterAcksOnItsOwnTopic) {
  // GIVEN the roles WHEN each answers THEN on a topic of its own, which the table has (the
  // permissions of each role follow from it); every observer shares sim/ack/observer.
  std::set<std::string> topics;
  for (const auto& r : table::roles()) {
    if (r.name == "dynamics") continue;  // the master publishes the ticks, it never acks
    const std::string t = table::ack_topic(r.name);
    EXPECT_EQ(t, "sim/ack/" + std::string(r.name));
    EXPECT_EQ(table::topic(t).type, table::kAckType) << t;
    topics.insert(t);
  }
  EXPECT_EQ(table::ack_topic("observer/cyclone"), "sim/ack/observer");
  topics.insert("sim/ack/observer");
  const std::vector<std::string> all = table::ack_topics();
  EXPECT_EQ(std::set<std::string>(all.begin(), all.end()), topics);
}

TEST(Validate, AnAckCountsOnlyOnTheTopicOfTheRoleItNames) {
  // GIVEN acks naming sensors WHEN one arrives on the sensors' topic and one on the controller's
  // THEN only the first is taken: a role answers only as itself.
  msg::LockstepAck a;
  a.service("sensors");
  a.tick(-1);
  EXPECT_EQ(validate::invalid_reason(a, "sim/ack/sensors"), "");
  const std::string why = validate::invalid_reason(a, "sim/ack/controller");
  EXPECT_NE(why.find("an ack naming 'sensors'"), std::string::npos) << why;
  a.service("observer/x");
  EXPECT_EQ(validate::invalid_reason(a, "sim/ack/observer"), "");
  EXPECT_NE(validate::invalid_reason(a, "sim/ack/sensors"), "");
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

TEST(SimEvent, AContactsFieldsGoThroughTheWireAsTheyAre) {
  // GIVEN a walker crash of vehicle 2 as the dynamics tells it
  ContactSample c;
  c.tick = 812;
  c.time_s = 8.12;
  c.vehicle_id = 2;
  c.kind = "crash";
  c.hit = "walker";
  c.hit_index = 3;
  c.speed_mps = 0.75;
  c.clearance_m = -0.02;
  c.position_m = math::Vec3(4.0, -1.5, 1.2);
  c.text = "walker 3 at 0.75 m/s, clearance -0.02 m at (4, -1.5, 1.2)";
  // WHEN it is written as a SimEvent and read back from its CDR bytes
  Topic<msg::SimEvent>::PubSub type;
  msg::SimEvent m = to_msg(c);
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&m)());
  ASSERT_TRUE(type.serialize(&m, &payload));
  msg::SimEvent back;
  ASSERT_TRUE(type.deserialize(&payload, &back));
  const ContactSample r = from_msg(back);
  // THEN every field is the same
  EXPECT_EQ(r.tick, c.tick);
  EXPECT_EQ(r.time_s, c.time_s);
  EXPECT_EQ(r.vehicle_id, c.vehicle_id);
  EXPECT_EQ(r.kind, c.kind);
  EXPECT_EQ(r.hit, c.hit);
  EXPECT_EQ(r.hit_index, c.hit_index);
  EXPECT_EQ(r.speed_mps, c.speed_mps);
  EXPECT_EQ(r.clearance_m, c.clearance_m);
  EXPECT_EQ(r.position_m, c.position_m);
  EXPECT_EQ(r.text, c.text);
  // AND an event that is no contact has no hit
  msg::SimEvent start;
  start.kind("start");
  EXPECT_TRUE(from_msg(start).hit.empty());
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
            if (!m) m = motors_.reader().take_tick(k, vehicle_id());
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
  service::AckInputs& acks_ = acks([this](const msg::LockstepAck& a) {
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

// Runs Master and Echo for 50 ticks in threads of this process; with `bus`, over it.
void expect_lockstep_of_two(Master& master, Echo& echo);

ServiceOptions two_roles(int domain) {
  ServiceOptions o;
  o.domain = domain;
  o.qos_file = dds::default_qos_file();
  o.scenario.services.executables = {{"dynamics", "test"}, {"controller", "test"}};
  o.scenario.run.ready_timeout_s = 20.0;
  return o;
}

TEST(Service, TwoServicesInOneProcessRunALockstepFromTheirHellos) {
  // GIVEN a run of two roles in one process (no process-wide state), on a domain of its own
  const ServiceOptions o = two_roles(201);
  Master master(o, 50);
  Echo echo(o);
  expect_lockstep_of_two(master, echo);
  // and the ports it declared are what --ports shows, the skeleton's own included
  const std::string ports = echo.ports_table();
  EXPECT_NE(ports.find("reads vehicle/state uav::msg::VehicleState current required"),
            std::string::npos);
  EXPECT_NE(ports.find("writes sim/ack/controller uav::msg::LockstepAck"), std::string::npos);
  EXPECT_EQ(ports.find("writes sim/ack/sensors"), std::string::npos);
  EXPECT_NE(ports.find("reads sim/end uav::msg::SimEnd newest optional end of run"),
            std::string::npos);
}

TEST(Service, TwoServicesOverTheInProcessBusRunTheSameLockstep) {
  // GIVEN the same two roles sharing an in-process bus of the per-tick topics, as the composed
  // process of a whole lockstep run does
  const ServiceOptions o = two_roles(207);
  dds::LocalBus bus(table::in_process_topics());
  Master master(o, 50);
  Echo echo(o);
  master.set_local_bus(&bus);
  echo.set_local_bus(&bus);
  // WHEN both run THEN readiness (the bus's counts stand for DDS matches) and every tick are as
  // over DDS
  expect_lockstep_of_two(master, echo);
}

void expect_lockstep_of_two(Master& master, Echo& echo) {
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
}

TEST(LocalBus, ReadersInTheProcessGetEverySampleAndDdsCarriesItOnlyToReadersOutside) {
  // GIVEN a writer and a reader of vehicle/state on a bus that carries it, in two participants,
  // and a reader outside the process's bus (a viewer's), on a domain of their own
  dds::LocalBus bus({"vehicle/state"});
  const auto parts = dds::run_partitions("bus-test", false);
  dds::Participant a(208, "a", dds::default_qos_file(), "uav_participant", parts, &bus);
  dds::Participant b(208, "b", dds::default_qos_file(), "uav_participant", parts, &bus);
  dds::Writer<msg::VehicleState> writer(a, "control");
  std::mutex mutex;
  std::vector<dds::Origin> origins;
  dds::Reader<msg::VehicleState> inside(b, "control", nullptr, 64, nullptr,
                                        Topic<msg::VehicleState>::kName, true);
  dds::Reader<msg::VehicleState> watched(b, "control", [&](const msg::VehicleState&) {
    std::lock_guard<std::mutex> lock(mutex);
    origins.push_back(dds::callback_origin());
  });
  auto outside = std::make_unique<dds::Participant>(208, "outside", dds::default_qos_file(),
                                                    "uav_participant", parts);
  auto viewer = std::make_unique<dds::Reader<msg::VehicleState>>(*outside, "control");
  // THEN the writer counts both readers of the process and the one over DDS; the readers of the
  // process count their writer there
  ASSERT_TRUE(a.waker().wait_until([&] { return writer.matched() == 3 && viewer->matched() == 1; },
                                   std::chrono::seconds(10)));
  EXPECT_EQ(inside.matched(), 1);
  // WHEN two vehicles' samples of two ticks are written, and one with a NaN
  const auto write = [&](std::uint32_t id, std::int64_t tick, double x) {
    msg::VehicleState v;
    v.vehicle_id(id);
    v.tick(tick);
    v.position_m({x, 0.0, 1.0});
    writer.write(v);
  };
  write(1, 0, 0.1);
  write(2, 0, 0.2);
  write(1, 1, 1.1);
  write(2, 1, 1.2);
  write(1, 2, std::nan(""));
  // THEN the reader of the process had them by the time write() returned, per vehicle, with the
  // writer's origin, and refused the NaN as a DDS reader does
  EXPECT_EQ(inside.received(), 4u);
  EXPECT_EQ(inside.refused(), 1u);
  const auto second = inside.take_tick(1, 2);
  const auto first = inside.take_tick(1, 1);
  ASSERT_TRUE(second.has_value() && first.has_value());
  EXPECT_DOUBLE_EQ(second->position_m()[0], 1.2);
  EXPECT_DOUBLE_EQ(first->position_m()[0], 1.1);
  {
    std::lock_guard<std::mutex> lock(mutex);
    ASSERT_EQ(origins.size(), 4u);
    for (const auto& o : origins) EXPECT_EQ(o, a.origin());
  }
  // and the reader outside got the same four over DDS
  ASSERT_TRUE(outside->waker().wait_until([&] { return viewer->received() == 4; },
                                          std::chrono::seconds(10)));
  // WHEN the reader outside leaves THEN the writer counts the two of the process, which still
  // get every sample
  viewer.reset();
  outside.reset();
  ASSERT_TRUE(
      a.waker().wait_until([&] { return writer.matched() == 2; }, std::chrono::seconds(10)));
  write(1, 3, 3.1);
  EXPECT_EQ(inside.received(), 5u);
  EXPECT_EQ(writer.written(), 6u);
  // and a topic the bus does not carry goes over DDS
  dds::Writer<msg::SimEvent> events(a, "control");
  dds::Reader<msg::SimEvent> events_in(b, "control");
  ASSERT_TRUE(a.waker().wait_until(
      [&] { return events.matched() == 1 && events_in.matched() == 1; }, std::chrono::seconds(10)));
  msg::SimEvent e;
  e.vehicle_id(1);
  e.kind("start");
  events.write(e);
  EXPECT_TRUE(
      b.waker().wait_until([&] { return events_in.received() == 1; }, std::chrono::seconds(10)));
}

TEST(Reader, CountsWhatANewerSampleReplacedBeforeItWasTaken) {
  // GIVEN a writer and a reader of vehicle/state in one participant, on a domain of their own
  dds::Participant p(205, "superseded", dds::default_qos_file(), "uav_participant",
                     dds::run_partitions("superseded-test", false));
  dds::Writer<msg::VehicleState> writer(p, "control");
  dds::Reader<msg::VehicleState> reader(p, "control", nullptr, 4);
  ASSERT_TRUE(p.waker().wait_until([&] { return writer.matched() == 1 && reader.matched() == 1; },
                                   std::chrono::seconds(10)));
  std::int64_t tick = 0;
  const auto write = [&](int n) {
    const std::uint64_t want = reader.received() + static_cast<std::uint64_t>(n);
    for (int i = 0; i < n; ++i) {
      msg::VehicleState v;
      v.vehicle_id(1);
      v.tick(tick++);
      writer.write(v);
    }
    ASSERT_TRUE(
        p.waker().wait_until([&] { return reader.received() == want; }, std::chrono::seconds(10)));
  };
  // WHEN three samples arrive before a "newest" read THEN the two before the newest were
  // superseded; reading the same newest again supersedes nothing.
  write(3);
  ASSERT_EQ(reader.latest()->tick(), 2);
  EXPECT_EQ(reader.superseded(), 2u);
  ASSERT_EQ(reader.latest()->tick(), 2);
  EXPECT_EQ(reader.superseded(), 2u);
  // WHEN two more arrive and the newest is taken THEN one more (tick 3) was superseded.
  write(2);
  ASSERT_EQ(reader.take_newest()->tick(), 4);
  EXPECT_EQ(reader.superseded(), 3u);
  // WHEN a tick is taken THEN the older ones never taken were superseded (5, 6 skipped for 7).
  write(3);
  ASSERT_EQ(reader.take_tick(7)->tick(), 7);
  EXPECT_EQ(reader.superseded(), 5u);
  // WHEN more arrive than the inbox holds (4) THEN the ones it dropped were superseded too, and
  // taking all of the rest supersedes nothing.
  write(6);
  EXPECT_EQ(reader.take_all().size(), 4u);
  EXPECT_EQ(reader.superseded(), 7u);
  EXPECT_EQ(reader.received(), 14u);
}

TEST(Reader, ACallbackKnowsWhichParticipantWroteTheSample) {
  // GIVEN two participants: the writer's origin is what the reader's callback sees, and it
  // differs from the reader's own participant's (a restarted service is a new origin).
  dds::Participant a(206, "a", dds::default_qos_file(), "uav_participant",
                     dds::run_partitions("origin-test", false));
  dds::Participant b(206, "b", dds::default_qos_file(), "uav_participant",
                     dds::run_partitions("origin-test", false));
  std::mutex mutex;
  std::vector<dds::Origin> seen;
  dds::Reader<msg::SimEvent> reader(b, "control", [&](const msg::SimEvent&) {
    std::lock_guard<std::mutex> lock(mutex);
    seen.push_back(dds::callback_origin());
  });
  dds::Writer<msg::SimEvent> writer(a, "control");
  ASSERT_TRUE(
      a.waker().wait_until([&] { return writer.matched() == 1; }, std::chrono::seconds(10)));
  msg::SimEvent e;
  e.vehicle_id(1);
  e.kind("start");
  writer.write(e);
  ASSERT_TRUE(
      b.waker().wait_until([&] { return reader.received() == 1; }, std::chrono::seconds(10)));
  std::lock_guard<std::mutex> lock(mutex);
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_EQ(seen[0], a.origin());
  EXPECT_NE(seen[0], b.origin());
  EXPECT_EQ(dds::callback_origin(), dds::Origin{});  // outside a callback: none
}

}  // namespace
}  // namespace uav
