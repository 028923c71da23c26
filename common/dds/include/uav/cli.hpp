// The command line every service shares:
//   --scenario FILE   the scenario (required)
//   --domain N        DDS domain id (default: $UAV_DOMAIN, else 0)
//   --out DIR         the run directory (default: .)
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
  Scenario scenario;
};

// Parses argv; prints a clear error followed by `help` and exits 2 on a bad option or scenario.
// `extra` may consume service-specific options (return true when it took argv[i], advancing i
// past any value).
ServiceOptions parse_service_options(
    int argc, char** argv, const std::string& help,
    const std::function<bool(int& i, int argc, char** argv)>& extra = nullptr);

}  // namespace uav
