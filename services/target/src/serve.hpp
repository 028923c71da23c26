// The DDS side shared by both target executables: once the path is known, publish it (latched)
// and answer every sim/clock tick with the target's state at that time.
//   reads   sim/clock (each tick)
//   writes  target/state (each tick, tagged with the clock's tick), target/path (latched, once),
//           sim/ack (lockstep answer)
//   late    the target is a function of simulation time only: nothing else to wait for.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "uav/cli.hpp"
#include "uav/dds.hpp"
#include "uav/math.hpp"
#include "uav/types.hpp"

namespace uav::target {

void serve(const ServiceOptions& options, dds::Participant& participant,
           const std::vector<math::Vec2>& path, const std::string& planner,
           const std::function<TargetSample(double time_s)>& target_at);

}  // namespace uav::target
