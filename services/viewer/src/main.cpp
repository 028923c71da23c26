#include <cstdlib>
#include <iostream>
#include <string>

#include "node.hpp"

int main(int argc, char** argv) {
  std::uint16_t port = uav::viewer::kDefaultPort;
  const auto extra = [&port](int& i, int argc, char** argv) {
    if (std::string(argv[i]) != "--port") return false;
    if (i + 1 >= argc) {
      std::cerr << argv[0] << ": --port needs a value\n";
      std::exit(2);
    }
    const std::string v = argv[++i];
    char* end = nullptr;
    const long p = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || *end != '\0' || p < 0 || p > 65535) {
      std::cerr << argv[0] << ": --port " << v << " is not a port in [0, 65535]\n";
      std::exit(2);
    }
    port = static_cast<std::uint16_t>(p);
    return true;
  };
  const uav::ServiceOptions options =
      uav::parse_service_options(argc, argv, uav::viewer::kHelp, extra);
  return uav::run_service("uav_viewer", [&] { uav::viewer::run_node(options, port); });
}
