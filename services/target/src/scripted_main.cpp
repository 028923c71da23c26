#include "scripted_node.hpp"

int main(int argc, char** argv) {
  const uav::ServiceOptions options =
      uav::parse_service_options(argc, argv, uav::target::kScriptedHelp);
  return uav::run_service("uav_target_scripted", [&] { uav::target::run_scripted_node(options); });
}
