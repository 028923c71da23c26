#include "node.hpp"

int main(int argc, char** argv) {
  const uav::ServiceOptions options = uav::parse_service_options(argc, argv, uav::avoidance::kHelp);
  return uav::run_service("uav_avoidance", [&] { uav::avoidance::run_node(options); });
}
