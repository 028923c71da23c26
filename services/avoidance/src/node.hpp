// uav_avoidance: the vortex field and its heuristics (report section 4).
//   reads   vehicle/state (tick k), target/state and sensors/proximity (tick k-1), sim/clock
//   writes  avoidance/command (tick k), sim/ack
//   rate    every vehicle/state sample
//   late    lockstep: waits for its inputs of tick k; realtime: uses the newest of each.
#pragma once

#include "uav/cli.hpp"

namespace uav::avoidance {

extern const char* kHelp;
void run_node(const ServiceOptions& options);

}  // namespace uav::avoidance
