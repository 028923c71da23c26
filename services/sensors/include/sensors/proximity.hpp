// The eight proximity beams of the vehicle (report section 2.5), cast over the OctoMap world.
//
//   input   the map (occupied voxels; everything else unknown), SensorsConfig, and one vehicle
//           sample per call (position and ZYX attitude)
//   output  per beam, in the order N, S, E, W, NE, NW, SE, SW: whether it hit and its status, the
//           range from the vehicle centre, the world origin and unit direction, and the hit point
//
// The beams are fixed to the body: they start at the vehicle centre and turn with yaw and tilt
// with roll and pitch (world direction = R(roll, pitch, yaw) * body direction). N is forward
// (+x body), W is left (+y), E right (-y), S backward; the diagonals lie halfway between.
//
// Range: the distance from the centre to the point where the beam enters the first occupied voxel
// cube (an exact ray-box intersection with that voxel, not its centre), if that is at most
// range_m (d0); otherwise no hit and range = range_m.
//
// Field of view (sensors.beam_fov_rad, off at 0): a beam is beam_rays rays spread evenly across
// its field of view in the body's horizontal plane, and reports the nearest of their ranges along
// its axis (a time-of-flight ranger gives a distance, not where in its cone it came from), so a
// thin obstacle between two beam axes is still seen. Each ray is a cast of its own.
//
// Self-filter: the vehicle's own body is the ball of self_radius_m around its centre. A beam is
// examined only from self_radius_m outward, as if the sensor sat on the hull: a voxel the beam
// crosses only inside that ball is never reported, and a voxel reaching from inside the ball to
// beyond it (an obstacle touching the hull) is reported at range self_radius_m. Starting the cast
// there, rather than casting from the centre and discarding near hits, keeps one cast per beam
// and cannot lose an obstacle that a discarded near voxel hid.
//
// Noise (off by default, as the report assumes ideal sensing): with noise_dropout p, each beam
// independently reports no hit with probability p; with noise_range_sigma_m > 0, a hit's range
// gets zero-mean Gaussian noise, clamped to [0, range_m]. The draws come from a std::mt19937
// seeded with noise_seed, a fixed number per beam and call whatever the beams hit, and are turned
// into uniform and Gaussian numbers by code of our own (Box-Muller), so the same seed and the
// same sequence of calls give the same readings with any standard library.
//
// Time-of-flight model (tof, a VL53L1X-class ranger; the same draws as above): a hit at ideal
// range r fails with probability p (r / range_m)^2 (a weaker return from farther away: p at the
// full range) with status kSignalFail; otherwise, when its noise draw lies beyond 3 sigma, it
// fails with status kSigmaFail (an outlier the ranger flags instead of reporting); otherwise
// it is a valid noisy range. A failed beam reports no hit (range = range_m), as a dropped one.
//
// Status: kValid for a hit, kOutOfRange when nothing is within range, kSignalFail for a beam that
// hit but dropped out (both models), kSigmaFail (tof only) as above.
#pragma once

#include <octomap/OcTree.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <random>

#include "uav/beams.hpp"
#include "uav/math.hpp"
#include "uav/scenario.hpp"
#include "uav/types.hpp"
#include "uav/walkers.hpp"

namespace uav::sensors {

// The beams' indices, names and body directions are the project's (uav/beams.hpp): the
// avoidance turns ranges back into points with the same directions.

// The ranger's verdict on a reading and the reading: the samples of sensors/proximity.
using BeamStatus = uav::BeamStatus;
using BeamReading = uav::BeamSample;

class ProximitySensors {
 public:
  // Keeps a reference to the map: it must outlive the sensors.
  ProximitySensors(const octomap::OcTree& map, const SensorsConfig& config);

  // Casts all eight beams from the vehicle's pose. Not const: the noise generator advances.
  // `walkers` are the world's walkers of the vehicle sample's tick (moving cylinders, not in the
  // map), met where a beam enters them (uav/walkers.hpp); a walker nearer than the map's hit is
  // the beam's hit, with the walker's velocity. `others` are the run's other vehicles, met as
  // spheres (with their velocity) as the walkers are. Throws std::invalid_argument when the
  // position or attitude is not finite.
  std::array<BeamReading, kBeamCount> cast(const VehicleSample& vehicle,
                                           const std::vector<MovingSphere>& others = {},
                                           const std::vector<WalkerSample>& walkers = {});

  double range_max() const { return config_.range_m; }

 private:
  // The ideal reading of one beam: entry distance into the first occupied voxel in
  // [self_radius, range_max], or no hit.
  BeamReading cast_beam(const math::Vec3& origin, const math::Vec3& direction) const;
  double uniform();          // in (0, 1)
  double standard_normal();  // N(0, 1)

  const octomap::OcTree& map_;
  SensorsConfig config_;
  std::mt19937 generator_;
};

}  // namespace uav::sensors
