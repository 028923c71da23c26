// uav_sensors: the obstacle world and the eight proximity beams (report section 2.5).
//   reads   vehicle/state (tick k), sim/clock (end of run)
//   writes  world/octomap (latched, once, before readiness), sensors/proximity (tick k), sim/ack
//   rate    every vehicle/state sample
//   late    lockstep: waits for vehicle/state(k); nothing else is an input.
#pragma once

#include "uav/cli.hpp"

namespace uav::sensors {

extern const char* kHelp;
void run_node(const ServiceOptions& options);

}  // namespace uav::sensors
