// The run as Foxglove's 3D panel draws it: foxglove.SceneUpdate and foxglove.FrameTransform
// messages in JSON (Foxglove's own schemas, services/viewer/schemas/), built from the Scene the
// page draws too. Frame "world" (z up, metres); the vehicle's frame "vehicle" (body FLU).
//
// Entities (an entity replaces the one of the same id that came before; lifetime 0: until then):
//   world update (obstacles and path; sent again only when they change, latched):
//     "obstacle/N"  the scenario's obstacle N: a cube (box, wall) or a cylinder; metadata: kind
//     "map"         the occupied cells of the map as cubes, for a world given as a map file
//     "path"        the path the person walks, a line strip on the ground
//   scene update (at most 20 per second):
//     "vehicle"     body cube, four rotor discs (red while the motors are cut), heading arrow
//     "person"      a cylinder and a sphere for the head
//     "beams"       eight lines, from each beam's origin to its hit point or the end of its range
//                   (red: hit), in the IDL's order N, S, E, W, NE, NW, SE, SW; a sphere at each hit
//     "setpoint"    a sphere at the controller's setpoint
//     "status"      a text over the vehicle: failsafe stage, distance to the person
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "viewer.hpp"

namespace uav::viewer::foxglove {

inline constexpr const char* kWorldFrame = "world";
inline constexpr const char* kVehicleFrame = "vehicle";

// A solid of the world: a box turned about z, or an upright cylinder.
struct Solid {
  enum class Shape { kBox, kCylinder } shape = Shape::kBox;
  std::array<double, 3> centre_m{};
  std::array<double, 3> size_m{};  // box: edges; cylinder: diameter, diameter, height
  double yaw_rad = 0.0;
  std::string kind;  // shown on hover: "box", "cylinder", "wall", "cell"
};

// The vehicle's dimensions, from the scenario.
struct VehicleLook {
  double arm_length_m = 0.2;  // centre to each rotor (X configuration)
  double radius_m = 0.35;     // the clearance radius
};

// ZYX Euler angles (roll about x, then pitch about y, then yaw about z, applied yaw first) as a
// unit quaternion {x, y, z, w}.
std::array<double, 4> quaternion_zyx(double roll_rad, double pitch_rad, double yaw_rad);

// The obstacles, map cells and path; `time_s` stamps the entities.
std::string world_update_json(const std::vector<Solid>& obstacles,
                              const std::vector<Solid>& map_cells, const Scene::Path& path,
                              double time_s);
// The moving parts: whatever of them has arrived. An empty update before anything has.
std::string scene_update_json(const Scene::State& s, const VehicleLook& look);
// world -> vehicle at the vehicle's pose; empty when no vehicle state has arrived.
std::string frame_transform_json(const Scene::State& s);

// The schemas, as the channels advertise them (compact JSON).
const std::string& scene_update_schema();
const std::string& frame_transform_schema();

// A simulation time as a log time [ns] (negative and non-finite times are 0).
std::uint64_t time_ns(double time_s);

}  // namespace uav::viewer::foxglove
