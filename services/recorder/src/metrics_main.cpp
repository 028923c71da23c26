// uav_metrics: metrics.json of a run from its run.mcap, for a run whose recorder died (killed, or
// its machine lost) before it wrote metrics.json. The recorder writes every sample to run.mcap in
// the order it takes it, and the ground truth (GroundTruth) is the same code: the samples of
// run.mcap in file order give the same figures the recorder would have given for them. A run cut
// short gets the figures of what its run.mcap holds: in realtime all but the last second of
// wall time before the recorder died (its chunks close every second), in lockstep up to the last
// chunk written.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <nlohmann/json.hpp>

#include "recorder/ground_truth.hpp"
#include "uav/fatal.hpp"
#include "uav/mcap.hpp"
#include "uav/scenario.hpp"
#include "uav/topics.hpp"

namespace uav::recorder {
namespace {

const char* kUsage =
    "usage: uav_metrics RUN_DIR [--out DIR] [--scenario FILE]\n"
    "Computes metrics.json, vehicle_clearance.csv and world_footprint.csv of a run from its\n"
    "RUN_DIR/run.mcap and RUN_DIR/scenario.yaml, as the recorder does at the end of a run: for a\n"
    "run whose recorder died before it wrote them. run.mcap may be unfinished (no summary, or\n"
    "cut in the middle of a record): what it holds counts. metrics.json then says where its\n"
    "figures come from (recovered_from) and has no wall time or real-time factor (null).\n"
    "--out DIR       write the files there instead of RUN_DIR (created if missing)\n"
    "--scenario FILE the scenario the run flew, if not RUN_DIR/scenario.yaml\n"
    "Exit status: 0 done; 1 run.mcap unreadable or without a sample, or a file not written;\n"
    "2 usage.\n";

// The topics whose samples the ground truth takes, as the recorder takes them.
using Taken = std::tuple<msg::SimClock, msg::VehicleState, msg::SimEvent, msg::SimEnd,
                         msg::OctomapMsg, msg::WalkerStates, msg::TargetState, msg::ControlDebug,
                         msg::VehicleEstimate, msg::TargetTrack>;

using Decode = std::function<bool(const mcap::Message&)>;

// The decoder of one topic: the CDR bytes as DDS sent them (encapsulation header included, as
// the recorder writes them) to the sample, to the ground truth. false: it did not decode.
template <typename Msg>
Decode decoder(GroundTruth& truth) {
  return [&truth](const mcap::Message& m) {
    static typename Topic<Msg>::PubSub type;
    eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(m.size));
    std::memcpy(payload.data, m.data, m.size);
    payload.length = static_cast<std::uint32_t>(m.size);
    Msg sample;
    if (!type.deserialize(&payload, &sample)) return false;
    truth.take(sample);
    return true;
  };
}

// The decoder of a topic the ground truth takes; empty for the others (they are only counted).
Decode decoder_of(const std::string& topic, GroundTruth& truth) {
  Decode d;
  std::apply(
      [&](const auto&... sample) {
        ((topic == Topic<std::decay_t<decltype(sample)>>::kName
              ? void(d = decoder<std::decay_t<decltype(sample)>>(truth))
              : void()),
         ...);
      },
      Taken{});
  return d;
}

struct Options {
  std::string run_dir, out_dir, scenario;
  bool name_from_run = false;  // the scenario is RUN_DIR's copy
};

int usage_error(const std::string& why) {
  std::cerr << "uav_metrics: " << why << "\n" << kUsage;
  return 2;
}

int run(const Options& o) {
  const std::string mcap_path = o.run_dir + "/run.mcap";
  Scenario s = Scenario::load(o.scenario);
  // RUN_DIR/scenario.yaml is a copy: the run's name (its file's stem unless it names one) is
  // the one the launcher resolved, in RUN_DIR/scenario.json.
  if (o.name_from_run) {
    std::ifstream resolved(o.run_dir + "/scenario.json");
    if (resolved) {
      const auto j = nlohmann::json::parse(resolved, nullptr, false);
      if (j.is_object() && j.contains("run") && j["run"].contains("name") &&
          j["run"]["name"].is_string()) {
        s.run.name = j["run"]["name"].get<std::string>();
      }
    }
  }
  std::filesystem::create_directories(o.out_dir);
  // First pass: the topics the recording has (in lockstep a tick is complete once each metrics
  // topic the run wrote came past it: the channels of the whole file say which).
  mcap::ReadOptions read;
  read.tolerate_cut = true;
  const mcap::Summary summary = mcap::read_messages(mcap_path, nullptr, read);
  std::vector<std::string> topics;
  for (const auto& [id, ch] : summary.channels) topics.push_back(ch.topic);
  GroundTruth truth(s, o.out_dir, [&] { return topics; }, "uav_metrics");

  std::map<std::uint16_t, Decode> decoders;
  for (const auto& [id, ch] : summary.channels) decoders[id] = decoder_of(ch.topic, truth);
  std::map<std::string, std::uint64_t> received;
  std::map<std::string, std::uint64_t> undecodable;
  double last_log_s = 0.0;
  mcap::read_messages(
      mcap_path,
      [&](const mcap::Message& m) {
        const std::string& topic = summary.channels.at(m.channel_id).topic;
        ++received[topic];
        last_log_s = std::max(last_log_s, static_cast<double>(m.log_time_ns) * 1e-9);
        const Decode& d = decoders.at(m.channel_id);
        if (d && !d(m)) ++undecodable[topic];
      },
      read);
  if (summary.messages == 0) {
    std::cerr << "uav_metrics: error: " << mcap_path
              << " holds no sample (a recorder that died before its first chunk was written)\n";
    return 1;
  }
  for (const auto& [topic, n] : undecodable) {
    std::cerr << "uav_metrics: warning: " << n << " sample(s) of " << topic
              << " in run.mcap did not decode (another type than idl/uav_msgs.idl); left out\n";
  }
  Metrics m = truth.finish(0.0);
  m.samples_received = received;
  Recovery r;
  r.file = "run.mcap";
  r.finished = summary.has_footer;
  r.through_s = last_log_s;
  m.recovered = r;
  const std::string out = o.out_dir + "/metrics.json";
  std::ofstream f(out + ".tmp");
  f << to_json(m);
  f.close();
  if (!f || std::rename((out + ".tmp").c_str(), out.c_str()) != 0) {
    std::cerr << "uav_metrics: error: " << out << ": " << std::strerror(errno) << "\n";
    return 1;
  }
  std::cout << "uav_metrics: " << out << " from " << mcap_path << ": " << summary.messages
            << " samples through t = " << last_log_s << " s"
            << (summary.has_footer ? "" : ", an unfinished file (no summary")
            << (summary.cut_bytes ? ", cut inside a record)" : summary.has_footer ? "" : ")")
            << "; verdict " << verdict(m) << "\n";
  return 0;
}

}  // namespace
}  // namespace uav::recorder

int main(int argc, char** argv) {
  using uav::recorder::usage_error;
  uav::recorder::Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << uav::recorder::kUsage;
      return 0;
    }
    if (a == "--out" || a == "--scenario") {
      if (i + 1 >= argc) return usage_error(a + " wants a value");
      (a == "--out" ? o.out_dir : o.scenario) = argv[++i];
    } else if (!a.empty() && a[0] == '-') {
      return usage_error("unknown option " + a);
    } else if (o.run_dir.empty()) {
      o.run_dir = a;
    } else {
      return usage_error("one RUN_DIR only, got " + o.run_dir + " and " + a);
    }
  }
  if (o.run_dir.empty()) return usage_error("RUN_DIR is missing");
  if (o.out_dir.empty()) o.out_dir = o.run_dir;
  if (o.scenario.empty()) {
    o.scenario = o.run_dir + "/scenario.yaml";
    o.name_from_run = true;
  }
  try {
    return uav::recorder::run(o);
  } catch (const std::exception& e) {
    std::cerr << "uav_metrics: error: " << uav::fatal::describe(std::current_exception()) << "\n";
    return 1;
  }
}
