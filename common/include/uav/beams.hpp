// The eight horizontal proximity beams (report section 2.5), fixed to the body: their order on
// sensors/proximity and their directions in the body frame (FLU). N is forward (+x body), W left
// (+y), E right (-y), S backward; the diagonals lie halfway between. The sensors cast them; the
// avoidance, flying on an estimate, turns each range back into a point with the estimated pose.
#pragma once

#include <array>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

#include "uav/math.hpp"

namespace uav {

enum BeamIndex : std::size_t {
  kNorth = 0,
  kSouth,
  kEast,
  kWest,
  kNorthEast,
  kNorthWest,
  kSouthEast,
  kSouthWest,
  kBeamCount
};

inline constexpr std::array<const char*, kBeamCount> kBeamNames = {"N",  "S",  "E",  "W",
                                                                   "NE", "NW", "SE", "SW"};

// Unit direction of a beam in the body frame; throws std::out_of_range for no such beam.
inline math::Vec3 beam_direction_body(std::size_t beam) {
  const double d = std::sqrt(0.5);
  switch (beam) {
    case kNorth:
      return {1.0, 0.0, 0.0};
    case kSouth:
      return {-1.0, 0.0, 0.0};
    case kEast:
      return {0.0, -1.0, 0.0};
    case kWest:
      return {0.0, 1.0, 0.0};
    case kNorthEast:
      return {d, -d, 0.0};
    case kNorthWest:
      return {d, d, 0.0};
    case kSouthEast:
      return {-d, -d, 0.0};
    case kSouthWest:
      return {-d, d, 0.0};
    default:
      throw std::out_of_range("beam_direction_body: no beam " + std::to_string(beam));
  }
}

}  // namespace uav
