#include "planner_node.hpp"

#include <iostream>

#include "serve.hpp"
#include "target/planner.hpp"
#include "uav/world.hpp"

namespace uav::target {

const char* kPlannerHelp =
    "uav_target_planner: the walking person of scenarios 2-4, on a path planned by OMPL's\n"
    "RRT-Connect (seed target.seed) through the map, corners rounded by quadratic Bezier.\n"
    "  reads   world/octomap (latched), sim/clock (each tick)\n"
    "  writes  target/path (latched), target/state (each tick), sim/ack (lockstep)\n"
    "  No map within target.map_timeout or no path within target.plan_time: exit status 1.\n";

void run_planner_node(const ServiceOptions& o) {
  const Scenario& s = o.scenario;
  dds::Participant participant(o.domain, "target", o.qos_file);
  std::unique_ptr<octomap::OcTree> map;
  if (s.world.empty()) {
    // No world in this run (e.g. scenario 1 with the planner swapped in): plan in free space.
    map = std::make_unique<octomap::OcTree>(s.world.resolution_m);
  } else {
    dds::Reader<msg::OctomapMsg> map_reader(participant, "latched");
    if (!dds::wait_until([&] { return map_reader.latest().has_value(); },
                         std::chrono::duration<double>(s.target.map_timeout_s))) {
      if (dds::stop_requested()) return;
      throw std::runtime_error(
          "no world/octomap within target.map_timeout = " + std::to_string(s.target.map_timeout_s) +
          " s (is the sensors service running?)");
    }
    const msg::OctomapMsg m = *map_reader.latest();
    map = world::from_bytes(m.data());
  }
  const PlannedPath path = plan_path(*map, s.target);
  std::cerr << "uav_target_planner: RRT-Connect (seed " << s.target.seed << ") found "
            << path.waypoints.size() << " waypoints, " << path.length_m << " m\n";
  const PathWalker walker(path.smoothed, s.target.speed_mps, s.target.start_delay_s);
  serve(o, participant, path.smoothed, "rrt_connect", [&](double t) { return walker.at(t); });
}

}  // namespace uav::target
