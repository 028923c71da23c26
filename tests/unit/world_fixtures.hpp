// Small obstacle worlds for the unit tests of what looks at the map (the beams, the detector).
#pragma once

#include <octomap/OcTree.h>

#include <memory>
#include <utility>
#include <vector>

#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/world.hpp"

namespace uav::test {

// An axis-aligned box, world frame.
inline Obstacle box(const math::Vec3& centre, const math::Vec3& size) {
  Obstacle o;
  o.kind = Obstacle::Kind::kBox;
  o.center_m = {centre.x(), centre.y(), centre.z()};
  o.size_m = {size.x(), size.y(), size.z()};
  return o;
}

// The OctoMap of those obstacles at `resolution_m`.
inline std::unique_ptr<octomap::OcTree> map_of(std::vector<Obstacle> obstacles,
                                               double resolution_m = 0.05) {
  WorldConfig w;
  w.resolution_m = resolution_m;
  w.obstacles = std::move(obstacles);
  return world::build_map(w);
}

}  // namespace uav::test
