#include "planner_node.hpp"

int main(int argc, char** argv) {
  const uav::ServiceOptions options =
      uav::parse_service_options(argc, argv, uav::target::kPlannerHelp);
  return uav::run_service("uav_target_planner", [&] { uav::target::run_planner_node(options); });
}
