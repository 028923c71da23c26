#include "node.hpp"

int main(int argc, char** argv) {
  const uav::ServiceOptions options = uav::parse_service_options(argc, argv, uav::recorder::kHelp);
  return uav::run_service("uav_recorder", [&] { uav::recorder::run_node(options); });
}
