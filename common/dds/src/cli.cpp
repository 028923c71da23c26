#include "uav/cli.hpp"

#include <cstdlib>
#include <iostream>

#include "uav/dds.hpp"

namespace uav {

ServiceOptions parse_service_options(int argc, char** argv, const std::string& help,
                                     const std::function<bool(int&, int, char**)>& extra) {
  ServiceOptions o;
  if (const char* d = std::getenv("UAV_DOMAIN")) o.domain = std::atoi(d);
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
  if (!qos_given) o.qos_file = dds::default_qos_file();
  return o;
}

}  // namespace uav
