// uav_controller: the cascaded follow controller and the mixer (report sections 2.6, 3, 4.5).
//   reads   vehicle/state (tick k), target/state and avoidance/command (tick k-1, one tick of
//           latency), sim/clock (end of run)
//   writes  control/motors and control/debug (tick k), sim/ack
//   rate    every vehicle/state sample (run.rate_hz)
//   late    lockstep: waits for the inputs of tick k (the run fails at dynamics' step timeout);
//           no target yet: holds the position where it is; no avoidance service in the run:
//           avoidance is zero.
#pragma once

#include "uav/cli.hpp"

namespace uav::controller {

extern const char* kHelp;
void run_node(const ServiceOptions& options);

}  // namespace uav::controller
