#include "node.hpp"

int main(int argc, char** argv) {
  const uav::ServiceOptions options = uav::parse_service_options(argc, argv, uav::dynamics::kHelp);
  int code = 1;
  const int failed =
      uav::run_service("uav_dynamics", [&] { code = uav::dynamics::run_node(options); });
  return failed != 0 ? failed : code;
}
