// uav_target_planner: the target role of scenarios 2-4. The person walks a path that OMPL's
// RRT-Connect plans through the map (report sections 3.5-3.7).
//   reads   world/octomap (latched, waited for up to target.map_timeout), sim/clock
//   writes  target/path (latched), target/state (each tick), sim/ack
//   fails   no map in time, or no path within target.plan_time: a clear error, exit status 1
//           (deploy/run.sh then stops the run).
#pragma once

#include "uav/cli.hpp"

namespace uav::target {

extern const char* kPlannerHelp;
void run_planner_node(const ServiceOptions& options);

}  // namespace uav::target
