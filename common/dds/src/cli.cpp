#include "uav/cli.hpp"

#include <cctype>
#include <cstdlib>
#include <iostream>

#include "uav/dds.hpp"

namespace uav {

bool valid_run_id(const std::string& id) {
  if (id.empty() || id.size() > 64) return false;
  for (const char c : id) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == '.')) {
      return false;
    }
  }
  return true;
}

ServiceOptions parse_service_options(int argc, char** argv, const std::string& help,
                                     const std::function<bool(int&, int, char**)>& extra) {
  ServiceOptions o;
  if (const char* d = std::getenv("UAV_DOMAIN")) o.domain = std::atoi(d);
  if (const char* r = std::getenv("UAV_RUN_ID")) o.run_id = r;
  bool qos_given = false;
  const std::string& usage = help;
  auto value = [&](int& i) -> std::string {
    if (i + 1 >= argc) {
      std::cerr << argv[0] << ": " << argv[i] << " needs a value\n" << usage;
      std::exit(2);
    }
    return argv[++i];
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::cout << usage;
      std::exit(0);
    } else if (a == "--scenario") {
      o.scenario_file = value(i);
    } else if (a == "--domain") {
      const std::string v = value(i);
      char* end = nullptr;
      const long d = std::strtol(v.c_str(), &end, 10);
      if (*end != '\0' || d < 0 || d > 232) {
        std::cerr << argv[0] << ": --domain " << v << " is not a domain id in [0, 232]\n";
        std::exit(2);
      }
      o.domain = static_cast<int>(d);
    } else if (a == "--out") {
      o.out_dir = value(i);
    } else if (a == "--qos") {
      o.qos_file = value(i);
      qos_given = true;
    } else if (a == "--run-id") {
      o.run_id = value(i);
    } else if (!(extra && extra(i, argc, argv))) {
      std::cerr << argv[0] << ": unknown option " << a << "\n" << usage;
      std::exit(2);
    }
  }
  if (o.scenario_file.empty()) {
    std::cerr << argv[0] << ": --scenario FILE is required\n" << usage;
    std::exit(2);
  }
  try {
    o.scenario = Scenario::load(o.scenario_file);
  } catch (const ParamError& e) {
    std::cerr << argv[0] << ": " << e.what() << "\n";
    std::exit(2);
  }
  if (!o.run_id.empty() && !valid_run_id(o.run_id)) {
    std::cerr << argv[0] << ": --run-id " << o.run_id
              << ": a run id has 1 to 64 letters, digits, '-', '_' or '.'\n";
    std::exit(2);
  }
  if (!qos_given) o.qos_file = dds::default_qos_file();
  return o;
}

}  // namespace uav
