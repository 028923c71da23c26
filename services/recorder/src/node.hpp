// uav_recorder: every topic to the run directory, and metrics.json at the end.
//   reads   every topic (record profile: reliable, keep-all; latched topics transient-local)
//   writes  RUN_DIR/<topic>.csv (one row per sample, full precision), world_octomap.bt,
//           metrics.json (DESIGN.md keys, from ground truth)
//   end     on sim/clock end_of_run it waits until every writer has left (each flushes to
//           us first), then writes metrics.json; on SIGINT it writes what it has.
//   It answers only readiness, never a tick: it is not on the lockstep's critical path.
#pragma once

#include "uav/cli.hpp"

namespace uav::recorder {

extern const char* kHelp;
void run_node(const ServiceOptions& options);

}  // namespace uav::recorder
