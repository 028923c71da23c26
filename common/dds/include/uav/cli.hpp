// The command line every service shares:
//   --scenario FILE   the scenario (required)
//   --domain N        DDS domain id (default: $UAV_DOMAIN, else 0)
//   --out DIR         the run directory (default: .)
//   --run-id ID       the run's DDS partition is uav/ID (default: $UAV_RUN_ID, else none)
//   --qos FILE        Fast DDS XML profiles (default: share/uav-follow/qos/profiles.xml next to
//                     the executable's bin directory)
// (uav::service::main adds --help and --ports.)
#pragma once

#include <functional>
#include <string>

#include "uav/scenario.hpp"

namespace uav {

struct ServiceOptions {
  std::string scenario_file;
  int domain = 0;
  std::string out_dir = ".";
  std::string qos_file;
  // The run this service belongs to (--run-id, else $UAV_RUN_ID): its DDS entities join the
  // partition "uav/RUN_ID", so two runs on one domain never see each other. Empty: the default
  // partition.
  std::string run_id;
  Scenario scenario;
};

// Parses argv; prints a clear error followed by `help` and exits 2 on a bad option or scenario.
// `extra` may consume service-specific options (return true when it took argv[i], advancing i
// past any value).
// Whether `id` can name a run: 1 to 64 letters, digits, '-', '_' or '.'.
bool valid_run_id(const std::string& id);

ServiceOptions parse_service_options(
    int argc, char** argv, const std::string& help,
    const std::function<bool(int& i, int argc, char** argv)>& extra = nullptr);

}  // namespace uav
