#include "node.hpp"

int main(int argc, char** argv) {
  const uav::ServiceOptions options =
      uav::parse_service_options(argc, argv, uav::controller::kHelp);
  return uav::run_service("uav_controller", [&] { uav::controller::run_node(options); });
}
