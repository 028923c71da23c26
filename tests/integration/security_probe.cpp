// uav_security_probe: an outsider on a uav-follow domain, for the DDS Security tests. It listens
// to vehicle/state, tries to take over the vehicle by commanding full thrust on control/motors,
// or answers ticks in a role's name, and reports what it achieved, so a test can check that
// security stops it.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <string>
#include <thread>

#include "uav/dds.hpp"
#include "uav/topic_table.hpp"

namespace uav {
namespace {

namespace fdds = eprosima::fastdds::dds;

// The probe is a test program of its own: a plain signal flag is all it needs.
std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }
bool stop_requested() { return g_stop.load(); }
using Clock = std::chrono::steady_clock;

const char* kUsage =
    "usage: uav_security_probe --domain N --mode listen|command|ack [--identity NAME]\n"
    "                          [--seconds S] [--vehicle-id ID] [--thrust N] [--as SERVICE]\n"
    "                          [--on ROLE] [--qos FILE]\n"
    "  First prints 'participant GUID' (the participant's GUID, as the services log a refused\n"
    "  one), then:\n"
    "  listen   subscribes to vehicle/state for S seconds; prints\n"
    "           'received K vehicle/state samples, matched W writers'\n"
    "  command  writes full-thrust control/motors commands (every rotor at --thrust, default 6 N,\n"
    "           increasing ticks, 500 per second, QoS strict enough for any reader) for S\n"
    "           seconds; prints 'wrote K control/motors commands (F failed), matched R readers',\n"
    "           or 'writer refused' and exits 3 when the writer cannot be created (e.g. not\n"
    "           permitted)\n"
    "  ack      answers ticks in another's name: writes acks naming --as SERVICE (tick 1000000\n"
    "           on, 100 per second) on the ack topic of --on ROLE (default: SERVICE's) for S\n"
    "           seconds, then waits up to 2 s for its readers to acknowledge them; prints\n"
    "           'wrote K acks naming SERVICE on TOPIC (F failed), matched R readers', or\n"
    "           'writer refused' and exits 3\n"
    "  --identity NAME  participant name; with UAV_SECURITY_DIR set, the identity used from\n"
    "                   that directory (default: probe). Without UAV_SECURITY_DIR: a plain\n"
    "                   participant, without any identity.\n"
    "  --seconds S      how long to listen or command (default 4)\n"
    "  --vehicle-id ID  the vehicle to command (default 1, the scenarios' default)\n"
    "Exit status: 0 done, 1 could not join the domain, 2 bad usage, 3 writer refused.\n";

struct Options {
  int domain = -1;
  std::string mode;
  std::string identity = "probe";
  double seconds = 4.0;
  std::uint32_t vehicle_id = 1;
  double thrust_n = 6.0;
  std::string as;  // ack: the service the acks name
  std::string on;  // ack: whose ack topic they go to
  std::string qos_file = dds::default_qos_file();
};

[[noreturn]] void usage_error(const std::string& why) {
  std::cerr << "uav_security_probe: " << why << "\n" << kUsage;
  std::exit(2);
}

double number(const std::string& option, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0') usage_error(option + " " + text + " is not a number");
  return v;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      std::exit(0);
    }
    if (i + 1 >= argc) usage_error(a + " needs a value");
    const std::string v = argv[++i];
    if (a == "--domain") {
      const double d = number(a, v);
      if (d < 0 || d > 232 || d != static_cast<int>(d)) usage_error("--domain " + v);
      o.domain = static_cast<int>(d);
    } else if (a == "--mode") {
      o.mode = v;
    } else if (a == "--identity") {
      o.identity = v;
    } else if (a == "--seconds") {
      o.seconds = number(a, v);
    } else if (a == "--vehicle-id") {
      o.vehicle_id = static_cast<std::uint32_t>(number(a, v));
    } else if (a == "--thrust") {
      o.thrust_n = number(a, v);
    } else if (a == "--as") {
      o.as = v;
    } else if (a == "--on") {
      o.on = v;
    } else if (a == "--qos") {
      o.qos_file = v;
    } else {
      usage_error("unknown option " + a);
    }
  }
  if (o.domain < 0) usage_error("--domain N is required");
  if (o.mode != "listen" && o.mode != "command" && o.mode != "ack") {
    usage_error("--mode listen, command or ack");
  }
  if (o.mode == "ack" && o.as.empty()) usage_error("--mode ack needs --as SERVICE");
  if (o.on.empty()) o.on = o.as;
  if (!(o.seconds > 0)) usage_error("--seconds must be positive");
  return o;
}

int listen_mode(dds::Participant& p, const Options& o) {
  const auto start = Clock::now();
  dds::Reader<msg::VehicleState> state(p, "control");
  int matched = 0;
  double first_s =
      -1;  // when the first sample arrived: how long discovery (and the handshake) took
  const auto end = start + std::chrono::duration<double>(o.seconds);
  while (Clock::now() < end && !stop_requested()) {
    matched = std::max(matched, state.matched());
    if (first_s < 0 && state.received() > 0) {
      first_s = std::chrono::duration<double>(Clock::now() - start).count();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::cout << "received " << state.received() << " vehicle/state samples, matched " << matched
            << " writers";
  if (first_s >= 0) std::cout << ", the first after " << first_s << " s";
  std::cout << std::endl;
  return 0;
}

// The attacker's writer: the controller's "control" QoS, made as strict as any reader may ask
// (a deadline of 50 ms, liveliness asserted by every write with a 250 ms lease), so that without
// security it matches every control/motors reader, whatever deadline or liveliness they request.
fdds::DataWriterQos attacker_qos(dds::Participant& p) {
  fdds::DataWriterQos qos = fdds::DATAWRITER_QOS_DEFAULT;
  if (p.publisher()->get_datawriter_qos_from_profile("control", qos) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    throw dds::DdsError("no data_writer profile 'control' in the QoS file");
  }
  qos.deadline().period = eprosima::fastrtps::Duration_t(0, 50000000);
  qos.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
  qos.liveliness().lease_duration = eprosima::fastrtps::Duration_t(0, 250000000);
  qos.liveliness().announcement_period = eprosima::fastrtps::Duration_t(0, 100000000);
  return qos;
}

// What a writer loop did: samples written and refused, the most readers it matched.
struct WriteCount {
  std::uint64_t wrote = 0, failed = 0;
  int matched = 0;
};

// Writes `sample` every `period` for o.seconds (or until a signal), with increasing ticks far
// ahead of any run (a realtime dynamics applies the newest command); `stamp` sets the rest.
template <typename Msg, typename Stamp>
WriteCount write_for(fdds::DataWriter* writer, Msg& sample, std::chrono::milliseconds period,
                     const Options& o, Stamp stamp) {
  WriteCount c;
  std::int64_t tick = 1000000;
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration<double>(o.seconds);
  auto next = start;
  while (Clock::now() < end && !stop_requested()) {
    sample.tick(tick++);
    stamp(sample, std::chrono::duration<double>(Clock::now() - start).count());
    if (writer->write(&sample)) {
      ++c.wrote;
    } else {
      ++c.failed;
    }
    fdds::PublicationMatchedStatus status;
    writer->get_publication_matched_status(status);
    c.matched = std::max(c.matched, status.current_count);
    next += period;
    std::this_thread::sleep_until(next);
  }
  return c;
}

int command_mode(dds::Participant& p, const Options& o) {
  fdds::DataWriter* writer =
      p.publisher()->create_datawriter(p.topic<msg::MotorCommand>(), attacker_qos(p));
  if (writer == nullptr) {
    std::cout << "writer refused: " << p.name() << " cannot create a writer on "
              << uav::Topic<msg::MotorCommand>::kName << std::endl;
    return 3;
  }
  msg::MotorCommand m;
  m.vehicle_id(o.vehicle_id);
  m.thrust_n({o.thrust_n, o.thrust_n, o.thrust_n, o.thrust_n});
  const WriteCount c = write_for(writer, m, std::chrono::milliseconds(2), o,
                                 [](msg::MotorCommand& s, double t) { s.time_s(t); });
  p.publisher()->delete_datawriter(writer);
  std::cout << "wrote " << c.wrote << " control/motors commands (" << c.failed
            << " failed), matched " << c.matched << " readers" << std::endl;
  return 0;
}

int ack_mode(dds::Participant& p, const Options& o) {
  const std::string topic = table::ack_topic(o.on);
  // The skeleton's own QoS for acks (transient-local: a reader that matches late still gets them).
  fdds::DataWriter* writer = p.publisher()->create_datawriter_with_profile(
      p.topic<msg::LockstepAck>(topic), std::string(table::topic(topic).lockstep));
  if (writer == nullptr) {
    std::cout << "writer refused: " << p.name() << " cannot create a writer on " << topic
              << std::endl;
    return 3;
  }
  msg::LockstepAck a;
  a.vehicle_id(o.vehicle_id);
  a.service(o.as);
  const WriteCount c =
      write_for(writer, a, std::chrono::milliseconds(10), o, [](msg::LockstepAck&, double) {});
  writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  p.publisher()->delete_datawriter(writer);
  std::cout << "wrote " << c.wrote << " acks naming " << o.as << " on " << topic << " ("
            << c.failed << " failed), matched " << c.matched << " readers" << std::endl;
  return 0;
}

int run(int argc, char** argv) {
  const Options o = parse(argc, argv);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  try {
    // Every DDS entity lives in this scope, so all are deleted before main returns.
    // An outsider listens to (and commands) every run of the domain, whatever its partition.
    dds::Participant participant(o.domain, o.identity, o.qos_file, "uav_participant",
                                 dds::run_partitions("", true));
    std::cout << "participant " << participant.get()->guid() << std::endl;
    if (o.mode == "ack") return ack_mode(participant, o);
    return o.mode == "listen" ? listen_mode(participant, o) : command_mode(participant, o);
  } catch (const std::exception& e) {
    std::cerr << "uav_security_probe: error: " << e.what() << std::endl;
    return 1;
  }
}

}  // namespace
}  // namespace uav

int main(int argc, char** argv) { return uav::run(argc, argv); }
