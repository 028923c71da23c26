// uav_dynamics: the lockstep master and the only source of ground truth.
//   reads   control/motors (four rotor thrusts), sim/ack (lockstep answers)
//   writes  sim/clock and vehicle/state each tick, sim/events (start, end, faults)
//   rate    run.rate_hz; lockstep: as fast as every service answers; realtime: wall clock
//   late    lockstep: a tick not answered within run.step_timeout_s fails the run, naming the
//           service; realtime: the latest motor command is held, and after
//           vehicle.motor_timeout_s without one the motors are cut (what real ESCs do).
#pragma once

#include "uav/cli.hpp"

namespace uav::dynamics {

extern const char* kHelp;
// Returns the process exit code.
int run_node(const ServiceOptions& options);

}  // namespace uav::dynamics
