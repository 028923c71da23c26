#include "node.hpp"

int main(int argc, char** argv) {
  const uav::ServiceOptions options = uav::parse_service_options(argc, argv, uav::sensors::kHelp);
  return uav::run_service("uav_sensors", [&] { uav::sensors::run_node(options); });
}
