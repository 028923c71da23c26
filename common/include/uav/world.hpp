// The obstacle world as an OctoMap OcTree, and the vehicle's clearance to it.
//
//   build_map   WorldConfig -> OcTree. Every primitive (box, cylinder, wall) is rasterised at
//               world.resolution_m: a voxel is occupied when its centre lies inside the solid
//               (closed: a centre on the surface counts as inside). Everything else stays
//               unknown, so ray casts over the map must ignore unknown cells. With map_file set
//               the map is read from that .bt (binary) or .ot (full) file instead, at the file's
//               own resolution, and any primitives are rasterised into it as well. A relative
//               map_file is taken relative to the working directory.
//   to_bytes    OcTree -> the OctoMap binary (.bt) stream, occupied/free per leaf (the payload of
//   from_bytes  world/octomap) and back; from_bytes checks the stream before OctoMap parses it
//               and throws std::runtime_error on anything malformed or truncated.
//   Clearance   a snapshot of the occupied voxels for fast distance queries: the distance from a
//               point to the nearest occupied voxel cube, up to a search radius.
//
// World frame, metres, z up; primitives stand on z = 0 unless they say otherwise (a box has a
// full 3D centre).
#pragma once

#include <octomap/OcTree.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "uav/math.hpp"
#include "uav/scenario.hpp"

namespace uav::world {

// Builds the map of a world (see the block above). Throws std::runtime_error naming the file when
// map_file cannot be read as an OcTree, or naming the obstacle when it lies outside the range an
// OcTree of that resolution can address (+-32768 voxels from the origin).
std::unique_ptr<octomap::OcTree> build_map(const WorldConfig& world);

// Rasterises one primitive into an existing map at the map's resolution (occupied log-odds set
// directly, inner nodes left stale: call map.updateInnerOccupancy() and map.prune() after the
// last one). Returns the number of voxels marked.
std::size_t rasterise(const Obstacle& obstacle, octomap::OcTree& map);

// The OctoMap binary stream of the map (what writeBinary writes to a .bt file).
std::vector<std::uint8_t> to_bytes(const octomap::OcTree& map);

// Parses an OctoMap binary stream; throws std::runtime_error when it is not one.
std::unique_ptr<octomap::OcTree> from_bytes(const std::vector<std::uint8_t>& bytes);

// The first occupied voxel along a ray: the ray from origin + start_m * direction (unit), cast
// by OctoMap (unknown cells are free) one voxel beyond max_range_m, and the distance from `origin`
// at which it enters that voxel's cube (the slab method: its face, not its centre), at least
// start_m; nullopt when none is entered within max_range_m. The sensors' beams (start: the hull)
// and the detector's line of sight (start: 0) ask it.
std::optional<double> first_occupied(const octomap::OcTree& map, const math::Vec3& origin,
                                     const math::Vec3& direction, double start_m,
                                     double max_range_m);

// Distance queries against the occupied voxels of a map. The constructor copies every occupied
// leaf (a pruned leaf stays one larger cube) into a uniform grid of coarse cells; a query visits
// the cells in growing shells around the point and stops as soon as no unvisited cell can hold a
// closer cube. The map is not referenced after construction.
class Clearance {
 public:
  explicit Clearance(const octomap::OcTree& map, double search_radius_m = 3.0);

  // Distance from p to the nearest occupied voxel's cube (0 when p is inside one), or +infinity
  // when no occupied voxel lies within the search radius; NaN when p is not finite.
  double distance_to_nearest(const math::Vec3& p) const;

  // distance_to_nearest(p) - vehicle_radius_m: the gap between a sphere of that radius and the
  // obstacles; negative means contact. +infinity when nothing lies within the search radius.
  double clearance(const math::Vec3& p, double vehicle_radius_m) const;

  double search_radius() const { return search_radius_m_; }
  std::size_t occupied_leaf_count() const { return leaf_count_; }

 private:
  struct Cube {
    math::Vec3 min;
    math::Vec3 max;
  };

  double search_radius_m_;
  double cell_m_ = 1.0;                       // edge of one grid cell
  math::Vec3 grid_min_ = math::Vec3::Zero();  // world corner of cell (0, 0, 0)
  std::array<long, 3> cells_ = {0, 0, 0};     // grid size in cells per axis
  std::vector<std::uint32_t> cell_start_;     // cubes of cell i: cubes_[start[i], start[i+1])
  std::vector<Cube> cubes_;                   // each cube once per cell it overlaps
  std::size_t leaf_count_ = 0;
};

}  // namespace uav::world
