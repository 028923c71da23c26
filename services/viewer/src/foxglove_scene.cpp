#include "foxglove_scene.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "foxglove_schemas.hpp"  // generated from services/viewer/schemas/

namespace uav::viewer::foxglove {

using nlohmann::json;

namespace {

constexpr double kPi = 3.14159265358979323846;
const char* const kBeamNames[8] = {"N", "S", "E", "W", "NE", "NW", "SE", "SW"};

// JSON has no NaN: a value that is not finite is drawn at 0 rather than making the message
// invalid for its schema.
double finite(double v) { return std::isfinite(v) ? v : 0.0; }

using Vec3 = std::array<double, 3>;
using Quat = std::array<double, 4>;

json vec3(const Vec3& v) { return {{"x", finite(v[0])}, {"y", finite(v[1])}, {"z", finite(v[2])}}; }

json pose(const Vec3& p, const Quat& q = {0.0, 0.0, 0.0, 1.0}) {
  return {{"position", vec3(p)},
          {"orientation", {{"x", q[0]}, {"y", q[1]}, {"z", q[2]}, {"w", q[3]}}}};
}

json color(double r, double g, double b, double a = 1.0) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}

json stamp(double time_s) {
  const std::uint64_t ns = time_ns(time_s);
  return {{"sec", ns / 1000000000u}, {"nsec", ns % 1000000000u}};
}

// Every field the schema requires, the primitive lists empty.
json entity(const std::string& id, double time_s) {
  return {{"timestamp", stamp(time_s)},
          {"frame_id", kWorldFrame},
          {"id", id},
          {"lifetime", {{"sec", 0}, {"nsec", 0}}},  // until replaced
          {"frame_locked", false},
          {"metadata", json::array()},
          {"arrows", json::array()},
          {"cubes", json::array()},
          {"spheres", json::array()},
          {"cylinders", json::array()},
          {"lines", json::array()},
          {"triangles", json::array()},
          {"texts", json::array()},
          {"models", json::array()}};
}

void meta(json& e, const std::string& key, const std::string& value) {
  e["metadata"].push_back({{"key", key}, {"value", value}});
}

json cube(const json& at, const Vec3& size, const json& c) {
  return {{"pose", at}, {"size", vec3(size)}, {"color", c}};
}

json sphere(const Vec3& centre, double diameter, const json& c) {
  return {{"pose", pose(centre)}, {"size", vec3({diameter, diameter, diameter})}, {"color", c}};
}

json cylinder(const json& at, const Vec3& size, const json& c) {
  return {
      {"pose", at}, {"size", vec3(size)}, {"bottom_scale", 1.0}, {"top_scale", 1.0}, {"color", c}};
}

enum LineType { kLineStrip = 0, kLineLoop = 1, kLineList = 2 };

json line(LineType type, const std::vector<Vec3>& points, double thickness, const json& c) {
  json pts = json::array();
  for (const Vec3& p : points) pts.push_back(vec3(p));
  return {{"type", static_cast<int>(type)}, {"pose", pose({0.0, 0.0, 0.0})},
          {"thickness", thickness},         {"scale_invariant", false},
          {"points", std::move(pts)},       {"color", c},
          {"colors", json::array()},        {"indices", json::array()}};
}

json solid(const Solid& s) {
  const json at = pose(s.centre_m, quaternion_zyx(0.0, 0.0, s.yaw_rad));
  const json grey = color(0.55, 0.57, 0.62, 1.0);
  return s.shape == Solid::Shape::kCylinder ? cylinder(at, s.size_m, grey)
                                            : cube(at, s.size_m, grey);
}

// R(roll, pitch, yaw) * v, ZYX.
Vec3 rotate(const VehicleView& v, const Vec3& b) {
  const double cf = std::cos(v.roll_rad), sf = std::sin(v.roll_rad);
  const double ct = std::cos(v.pitch_rad), st = std::sin(v.pitch_rad);
  const double cp = std::cos(v.yaw_rad), sp = std::sin(v.yaw_rad);
  return {cp * ct * b[0] + (cp * st * sf - sp * cf) * b[1] + (cp * st * cf + sp * sf) * b[2],
          sp * ct * b[0] + (sp * st * sf + cp * cf) * b[1] + (sp * st * cf - cp * sf) * b[2],
          -st * b[0] + ct * sf * b[1] + ct * cf * b[2]};
}

Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

json vehicle_entity(const VehicleView& v, const VehicleLook& look) {
  json e = entity("vehicle", v.time_s);
  const Quat q = quaternion_zyx(v.roll_rad, v.pitch_rad, v.yaw_rad);
  const double a = look.arm_length_m;
  const json body_colour = v.motors_cut ? color(0.85, 0.15, 0.15) : color(0.12, 0.22, 0.45);
  const json rotor_colour = v.motors_cut ? color(0.95, 0.3, 0.3, 0.8) : color(0.45, 0.7, 0.95, 0.8);
  e["cubes"].push_back(cube(pose(v.position_m, q), {0.6 * a, 0.6 * a, 0.3 * a}, body_colour));
  // X configuration: the rotors on the diagonals, a little above the centre of mass.
  const double d = a / std::sqrt(2.0);
  std::vector<Vec3> arms;
  const std::array<std::array<double, 2>, 4> rotors = {{{d, d}, {d, -d}, {-d, d}, {-d, -d}}};
  for (const auto& [bx, by] : rotors) {
    const Vec3 centre = add(v.position_m, rotate(v, {bx, by, 0.15 * a}));
    e["cylinders"].push_back(cylinder(pose(centre, q), {0.9 * a, 0.9 * a, 0.1 * a}, rotor_colour));
    arms.push_back(v.position_m);
    arms.push_back(centre);
  }
  e["lines"].push_back(line(kLineList, arms, 0.1 * a, body_colour));
  // The heading: an arrow along body x.
  e["arrows"].push_back({{"pose", pose(v.position_m, q)},
                         {"shaft_length", 1.5 * a},
                         {"shaft_diameter", 0.08 * a},
                         {"head_length", 0.5 * a},
                         {"head_diameter", 0.25 * a},
                         {"color", color(0.95, 0.75, 0.1)}});
  // The clearance radius, a ring at the vehicle's height.
  std::vector<Vec3> ring;
  for (int i = 0; i < 36; ++i) {
    const double t = 2.0 * kPi * i / 36.0;
    ring.push_back(
        add(v.position_m, {look.radius_m * std::cos(t), look.radius_m * std::sin(t), 0.0}));
  }
  e["lines"].push_back(line(kLineLoop, ring, 0.01, color(0.12, 0.22, 0.45, 0.5)));
  meta(e, "tick", std::to_string(v.tick));
  meta(e, "motors", v.motors_cut ? "cut" : "armed");
  return e;
}

json person_entity(const TargetView& t) {
  json e = entity("person", t.time_s);
  const Quat q = quaternion_zyx(0.0, 0.0, t.yaw_rad);
  const json orange = color(0.95, 0.5, 0.1);
  e["cylinders"].push_back(
      cylinder(pose({t.x_m, t.y_m, t.z_m + 0.75}, q), {0.4, 0.4, 1.5}, orange));
  e["spheres"].push_back(sphere({t.x_m, t.y_m, t.z_m + 1.63}, 0.26, orange));
  meta(e, "tick", std::to_string(t.tick));
  meta(e, "finished", t.finished ? "yes" : "no");
  return e;
}

json beams_entity(const BeamsView& b) {
  json e = entity("beams", b.time_s);
  for (std::size_t i = 0; i < b.beams.size(); ++i) {
    const BeamView& beam = b.beams[i];
    const json c = beam.hit ? color(0.9, 0.1, 0.1) : color(0.3, 0.75, 0.35, 0.6);
    e["lines"].push_back(line(kLineStrip, {beam.origin_m, beam.end_m}, 0.015, c));
    if (beam.hit) e["spheres"].push_back(sphere(beam.end_m, 0.06, c));
    meta(e, kBeamNames[i], fixed(beam.range_m, 3) + " m" + (beam.hit ? " (hit)" : ""));
  }
  meta(e, "tick", std::to_string(b.tick));
  return e;
}

}  // namespace

std::uint64_t time_ns(double time_s) {
  if (!std::isfinite(time_s) || time_s <= 0.0) return 0;
  return static_cast<std::uint64_t>(std::llround(time_s * 1e9));
}

std::array<double, 4> quaternion_zyx(double roll_rad, double pitch_rad, double yaw_rad) {
  const double cr = std::cos(0.5 * roll_rad), sr = std::sin(0.5 * roll_rad);
  const double cp = std::cos(0.5 * pitch_rad), sp = std::sin(0.5 * pitch_rad);
  const double cy = std::cos(0.5 * yaw_rad), sy = std::sin(0.5 * yaw_rad);
  return {sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy,
          cr * cp * cy + sr * sp * sy};
}

std::string world_update_json(const std::vector<Solid>& obstacles,
                              const std::vector<Solid>& map_cells, const Scene::Path& path,
                              double time_s) {
  json entities = json::array();
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    json e = entity("obstacle/" + std::to_string(i), time_s);
    const Solid& s = obstacles[i];
    e[s.shape == Solid::Shape::kCylinder ? "cylinders" : "cubes"].push_back(solid(s));
    meta(e, "kind", s.kind);
    entities.push_back(std::move(e));
  }
  if (!map_cells.empty()) {
    json e = entity("map", time_s);
    for (const Solid& s : map_cells) e["cubes"].push_back(solid(s));
    meta(e, "cells", std::to_string(map_cells.size()));
    entities.push_back(std::move(e));
  }
  const std::size_t n = std::min(path.x_m.size(), path.y_m.size());
  if (n >= 2) {
    json e = entity("path", time_s);
    std::vector<Vec3> points;
    points.reserve(n);
    for (std::size_t i = 0; i < n; ++i) points.push_back({path.x_m[i], path.y_m[i], 0.02});
    e["lines"].push_back(line(kLineStrip, points, 0.03, color(0.2, 0.65, 0.3, 0.9)));
    meta(e, "planner", path.planner);
    entities.push_back(std::move(e));
  }
  return json({{"deletions", json::array()}, {"entities", std::move(entities)}})
      .dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string scene_update_json(const Scene::State& s, const VehicleLook& look) {
  json entities = json::array();
  if (s.vehicle) entities.push_back(vehicle_entity(*s.vehicle, look));
  if (s.target) entities.push_back(person_entity(*s.target));
  if (s.beams) entities.push_back(beams_entity(*s.beams));
  if (s.setpoint) {
    json e = entity("setpoint", s.sim_time_s);
    e["spheres"].push_back(sphere(*s.setpoint, 0.12, color(0.95, 0.85, 0.1, 0.9)));
    entities.push_back(std::move(e));
  }
  if (s.vehicle) {
    std::string text = s.stage ? s.stage->first : "tick " + std::to_string(s.vehicle->tick);
    if (s.target) {
      text += ", " +
              fixed(std::hypot(s.vehicle->position_m[0] - s.target->x_m,
                               s.vehicle->position_m[1] - s.target->y_m),
                    2) +
              " m";
    }
    json e = entity("status", s.sim_time_s);
    e["texts"].push_back({{"pose", pose(add(s.vehicle->position_m, {0.0, 0.0, 0.45}))},
                          {"billboard", true},
                          {"font_size", 14.0},
                          {"scale_invariant", true},
                          {"color", color(1.0, 1.0, 1.0)},
                          {"text", text}});
    if (s.stage) meta(e, "reason", s.stage->second);
    entities.push_back(std::move(e));
  }
  return json({{"deletions", json::array()}, {"entities", std::move(entities)}})
      .dump(-1, ' ', false, json::error_handler_t::replace);
}

std::string frame_transform_json(const Scene::State& s) {
  if (!s.vehicle) return {};
  const VehicleView& v = *s.vehicle;
  const Quat q = quaternion_zyx(v.roll_rad, v.pitch_rad, v.yaw_rad);
  return json({{"timestamp", stamp(v.time_s)},
               {"parent_frame_id", kWorldFrame},
               {"child_frame_id", kVehicleFrame},
               {"translation", vec3(v.position_m)},
               {"rotation", {{"x", q[0]}, {"y", q[1]}, {"z", q[2]}, {"w", q[3]}}}})
      .dump();
}

const std::string& scene_update_schema() {
  static const std::string s = json::parse(kSceneUpdateSchema).dump();
  return s;
}

const std::string& frame_transform_schema() {
  static const std::string s = json::parse(kFrameTransformSchema).dump();
  return s;
}

}  // namespace uav::viewer::foxglove
