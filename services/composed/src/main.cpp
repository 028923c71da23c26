// uav_composed: every service of a run in one process, one thread each, over the same topics.
// When it plays every role of a lockstep run, the per-tick topics go in-process (dds::LocalBus)
// and the rest over DDS with the same QoS; otherwise every topic goes over DDS. deploy/run.sh
// --composed starts it for every role whose executable is one of ours; a role swapped for
// another program runs on its own.
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "uav/fatal.hpp"
#include "uav/service.hpp"
#include "uav/topic_table.hpp"

namespace uav {
namespace dynamics {
service::Factory factory();
}
namespace sensors {
service::Factory factory();
}
namespace target {
service::Factory scripted_factory();
service::Factory planner_factory();
}  // namespace target
namespace avoidance {
service::Factory factory();
}
namespace controller {
service::Factory factory();
}
namespace recorder {
service::Factory factory();
}
namespace estimator {
service::Factory factory();
service::Factory truth_factory();
}  // namespace estimator
namespace detector {
service::Factory factory();
}
namespace tracker {
service::Factory factory();
}
namespace world {
service::Factory factory();
service::Factory shadow_factory();
}  // namespace world
}  // namespace uav

namespace {

const char* kAbout =
    "uav_composed: the services of a run in one process, one thread each, over the same topics\n"
    "as separate processes; the recording of a lockstep run is the same bytes. When it plays\n"
    "every role of a lockstep run, the per-tick topics go in-process and the rest over DDS\n"
    "(UAV_IN_PROCESS=dds: every topic over DDS); otherwise every topic goes over DDS.\n"
    "It plays every role of the scenario whose executable it can host, or those of --roles.\n";

std::vector<uav::service::Factory> hosted() {
  return {
      uav::dynamics::factory(),       uav::sensors::factory(),   uav::target::scripted_factory(),
      uav::target::planner_factory(), uav::avoidance::factory(), uav::controller::factory(),
      uav::recorder::factory(),       uav::estimator::factory(), uav::estimator::truth_factory(),
      uav::detector::factory(),       uav::tracker::factory(),   uav::world::factory(),
      uav::world::shadow_factory()};
}

std::string basename(const std::string& path) { return path.substr(path.find_last_of('/') + 1); }

int run(int argc, char** argv) {
  std::string roles_option;
  std::ostringstream help;
  help << kAbout << "Hosts:";
  for (const auto& f : hosted()) help << " " << f.executable;
  help << "\n\nOptions:\n"
          "  --scenario FILE  scenario YAML (required)\n"
          "  --domain N       DDS domain id (default: $UAV_DOMAIN, else 0)\n"
          "  --out DIR        run directory for outputs (default: .)\n"
          "  --qos FILE       Fast DDS XML QoS profiles\n"
          "  --run-id ID      the run's DDS partition is uav/ID (default: $UAV_RUN_ID)\n"
          "  --roles A,B,...  the roles to play (default: every role it can host)\n"
          "  --help           this text\n";
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--help" || std::string(argv[i]) == "-h") {
      std::cout << help.str();
      return 0;
    }
  }
  const auto extra = [&roles_option](int& i, int argc, char** argv) {
    if (std::string(argv[i]) != "--roles") return false;
    if (i + 1 >= argc) {
      std::cerr << argv[0] << ": --roles needs a value\n";
      std::exit(2);
    }
    roles_option = argv[++i];
    return true;
  };
  const uav::ServiceOptions options = uav::parse_service_options(argc, argv, help.str(), extra);
  std::vector<std::string> wanted;
  std::stringstream list(roles_option);
  for (std::string r; std::getline(list, r, ',');) {
    if (!r.empty()) wanted.push_back(r);
  }
  std::vector<uav::service::Factory> chosen;
  for (const auto& row : uav::table::roles()) {
    const std::string role(row.name);
    if (!options.scenario.services.has(role)) continue;
    const bool asked =
        wanted.empty() || std::find(wanted.begin(), wanted.end(), role) != wanted.end();
    if (!asked) continue;
    const std::string exe = basename(options.scenario.services.executables.at(role));
    bool found = false;
    for (const auto& f : hosted()) {
      if (exe == f.executable) {
        chosen.push_back(f);
        found = true;
      }
    }
    if (!found && !wanted.empty()) {
      std::cerr << "uav_composed: role " << role << " is played by " << exe
                << ", which uav_composed cannot host (run it on its own)\n";
      return 2;
    }
  }
  for (const auto& w : wanted) {
    if (!options.scenario.services.has(w)) {
      std::cerr << "uav_composed: --roles " << w
                << ": the scenario has no such role (roles: " << uav::table::role_list() << ")\n";
      return 2;
    }
  }
  if (chosen.empty()) {
    std::cerr << "uav_composed: no role to play\n";
    return 2;
  }
  return uav::service::run_together(options, chosen);
}

}  // namespace

int main(int argc, char** argv) {
  // Whatever fails, in any service's thread, the process says why and exits 1.
  return uav::fatal::guarded_main("uav_composed", [&] { return run(argc, argv); });
}
