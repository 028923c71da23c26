// uav_viewer: the live view, a local web page drawing the run from above as it goes.
//   reads   sim/clock, vehicle/state, target/state, sensors/proximity, avoidance/command,
//           control/debug, control/status (telemetry profile: reliable, keep-last), and
//           world/octomap, target/path (latched: a viewer started late still gets them)
//   writes  nothing on DDS. Serves, on 127.0.0.1 only, http://127.0.0.1:PORT/ (the page) and
//           ws://127.0.0.1:PORT/ws (the scene as JSON, pushed to every client at most 20 times
//           per second of wall time; states in between are dropped)
//   It is not a role of the scenario: it answers neither the readiness handshake nor any tick,
//   and its DDS listeners only copy samples into the scene under a mutex, so it never holds up
//   the lockstep. It may start before the run (it waits for data), and exits after the
//   end-of-run marker once the final state is pushed, or on SIGINT/SIGTERM.
#pragma once

#include <cstdint>

#include "uav/cli.hpp"

namespace uav::viewer {

extern const char* kHelp;
constexpr std::uint16_t kDefaultPort = 8765;

// Prints "viewer: http://127.0.0.1:PORT/" on stdout once listening.
void run_node(const ServiceOptions& options, std::uint16_t port);

}  // namespace uav::viewer
