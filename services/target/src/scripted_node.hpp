// uav_target_scripted: the target role for scenario 1.
//   reads   sim/clock (each tick)
//   writes  target/state (each tick, tagged with the clock's tick), target/path (latched, once),
//           sim/ack (lockstep answer)
//   late    the target is a function of simulation time only: nothing else to wait for.
#pragma once

#include "uav/cli.hpp"

namespace uav::target {

extern const char* kScriptedHelp;
void run_scripted_node(const ServiceOptions& options);

}  // namespace uav::target
