// The declaration of every scenario parameter: key, range, unit and meaning. Defaults are the
// initial values of the config structs in scenario.hpp. Names follow the report's tables
// (section 5); the report's symbol is given where it helps.
#include "uav/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "uav/math.hpp"
#include "uav/roles.hpp"
#include "uav/topic_table.hpp"

namespace uav {

Schema person_schema(TargetConfig& c, const std::string& section) {
  Schema s(section);
  s.number("rate_hz", &c.rate_hz, 0.0, 1000.0, "Hz",
           "its tick rate: 0 is run.rate_hz; else run.rate_hz must be a multiple of it");
  s.choice("type", &c.kind,
           {{"line", TargetKind::kLine},
            {"sine", TargetKind::kSine},
            {"planner", TargetKind::kPlanner}},
           "scripted line or sine, or the OMPL RRT-Connect planner")
      .vector("start", &c.start_m, -1e4, 1e4, "m", "start point, world frame")
      .number("heading", &c.heading_rad, -math::kPi, math::kPi, "rad",
              "line/sine: direction of travel")
      .number("speed", &c.speed_mps, 0.0, 5.0, "m/s", "walking speed along the path")
      .number("amplitude", &c.amplitude_m, 0.0, 20.0, "m", "sine: lateral amplitude")
      .number("wavelength", &c.wavelength_m, 0.5, 1000.0, "m", "sine: length of one period")
      .number("start_delay", &c.start_delay_s, 0.0, 600.0, "s", "stands still this long first")
      .vector("goal", &c.goal_m, -1e4, 1e4, "m", "planner: goal point, world frame")
      .integer("seed", &c.seed, 0, 4294967295.0, "planner: OMPL seed (report: 5678)")
      .number("radius", &c.radius_m, 0.01, 5.0, "m", "planner: target's radius vs voxels")
      .number("plan_time", &c.plan_time_s, 0.01, 600.0, "s", "planner: RRT-Connect time limit")
      .number("bezier_strength", &c.bezier_strength, 0.0, 0.5, "",
              "planner: quadratic Bezier corner strength (section 3.7)")
      .vector("bounds", &c.bounds_m, -1e4, 1e4, "m", "planner: xmin, xmax, ymin, ymax")
      .number("map_timeout", &c.map_timeout_s, 0.1, 600.0, "s",
              "planner: waiting for world/octomap");
  return s;
}

namespace {

Schema run_schema(RunConfig& c) {
  Schema s("run");
  s.text("name", &c.name, "scenario name written to metrics.json (default: the file's stem)")
      .number("duration_s", &c.duration_s, 0.1, 3600.0, "s", "simulated time of the run")
      .number("rate_hz", &c.rate_hz, 10.0, 1000.0, "Hz", "tick rate of dynamics and services")
      .choice("mode", &c.mode,
              {{"lockstep", TimeMode::kLockstep}, {"realtime", TimeMode::kRealtime}},
              "lockstep: deterministic, as fast as possible; realtime: wall-clock paced")
      .number("settle_s", &c.settle_s, 0.0, 3600.0, "s", "metrics ignore the first settle_s")
      .integer("vehicle_id", &c.vehicle_id, 0, 1e9, "DDS key of the vehicle")
      .integer("seed", &c.seed, 0, 4294967295.0, "seed of the run's random parts")
      .number("step_timeout_s", &c.step_timeout_s, 0.1, 600.0, "s",
              "lockstep: a tick not answered within this fails the run, naming the service")
      .number("ready_timeout_s", &c.ready_timeout_s, 1.0, 600.0, "s",
              "every service must be matched on its topics within this")
      .integer("observers", &c.observers, 0, 16,
               "observers (services named observer...) the run waits for before tick 0")
      .flag("composed", &c.composed,
            "deploy/run.sh runs every service of ours in one process (as --composed)")
      .flag("csv", &c.csv,
            "the recorder writes a CSV per topic and the figures (run.mcap is always written); "
            "off for long runs");
  return s;
}

Schema vehicle_schema(VehicleConfig& c) {
  Schema s("vehicle");
  s.choice("preset", &c.preset,
           {{"none", VehicleConfig::Preset::kNone},
            {"hummingbird", VehicleConfig::Preset::kHummingbird},
            {"crazyflie", VehicleConfig::Preset::kCrazyflie}},
           "RotorPy's published airframe figures, set first; the section's keys override them")
      .number("mass_kg", &c.mass_kg, 0.01, 50.0, "kg", "total mass m")
      .vector("inertia_kgm2", &c.inertia_kgm2, 1e-5, 10.0, "kg m^2",
              "principal inertia Jxx, Jyy, Jzz about the centre of mass, body frame")
      .number("arm_length_m", &c.arm_length_m, 0.02, 2.0, "m", "centre to each rotor (X frame)")
      .number("thrust_coefficient", &c.thrust_coefficient, 1e-9, 1.0, "N/(rad/s)^2",
              "k_f: T_i = k_f w_i^2 (section 2.4)")
      .number("torque_coefficient", &c.torque_coefficient, 1e-12, 1.0, "N m/(rad/s)^2",
              "k_tau: reaction torque k_tau w_i^2 about the rotor axis (section 2.4)")
      .number("max_motor_thrust_n", &c.max_motor_thrust_n, 0.1, 500.0, "N", "per-rotor limit")
      .number("radius_m", &c.radius_m, 0.01, 5.0, "m", "drone radius: clearance is from here")
      .vector("initial_position_m", &c.initial_position_m, -1e4, 1e4, "m",
              "start position, world frame")
      .number("initial_yaw_rad", &c.initial_yaw_rad, -math::kPi, math::kPi, "rad", "start yaw")
      .number("motor_timeout_s", &c.motor_timeout_s, 0.01, 60.0, "s",
              "realtime: the motors hold the last command this long, then stop until one comes")
      .number("gear_height_m", &c.gear_height_m, 0.005, 1.0, "m",
              "centre of mass to the bottom of the landing feet: at rest on the ground z is this")
      .number("crash_speed_mps", &c.crash_speed_mps, 0.1, 50.0, "m/s",
              "a ground contact faster than this is a crash (any obstacle contact is one)")
      .flag("crash_ends_flight", &c.crash_ends_flight,
            "a crash cuts the motors for good and the vehicle falls from where it touched "
            "(false: it flies on through what it hit)")
      .number("motor_time_constant_s", &c.motor_time_constant_s, 0.0, 1.0, "s",
              "tau_m: the rotor speeds lag their command, dw/dt = (w_cmd - w) / tau_m, thrust "
              "k_f w^2 (RotorPy; 0: none)")
      .vector("drag_linear", &c.drag_linear, 0.0, 100.0, "N/(m/s)",
              "body drag -k v per body axis x, y, z (not in RotorPy; 0: none)")
      .vector("drag_quadratic", &c.drag_quadratic, 0.0, 100.0, "N/(m/s)^2",
              "c_Dx, c_Dy, c_Dz: parasitic drag -|v| diag(c_D) v on the body airspeed v "
              "(RotorPy; 0: none)")
      .number("rotor_drag_kd", &c.rotor_drag_kd, 0.0, 0.1, "N/(m/s)/(rad/s)",
              "k_d: rotor drag in the rotor plane, -k_d w_i v_i at each hub (RotorPy; 0: none)")
      .number("rotor_drag_kz", &c.rotor_drag_kz, 0.0, 0.1, "N/(m/s)/(rad/s)",
              "k_z: rotor drag along the rotor axis, -k_z w_i v_i,z at each hub (RotorPy; 0: none)")
      .number("translational_lift_kh", &c.translational_lift_kh, 0.0, 1.0, "N/(m/s)^2",
              "k_h: each rotor's thrust plus k_h (v_i,x^2 + v_i,y^2) (RotorPy; 0: none)")
      .number("flapping_moment_kflap", &c.flapping_moment_kflap, 0.0, 0.01, "N m/(m/s)/(rad/s)",
              "k_flap: a moment -k_flap w_i (v_i x e_z) at each hub (RotorPy; 0: none)")
      .flag("ground_effect", &c.ground_effect,
            "thrust times 1 / (1 - (R / 4 z)^2) near the ground (Cheeseman-Bennett)")
      .number("rotor_radius_m", &c.rotor_radius_m, 0.005, 1.0, "m",
              "R: propeller radius, for the ground effect")
      .choice("integrator", &c.integrator,
              {{"fast", VehicleConfig::Integrator::kFast},
               {"reference", VehicleConfig::Integrator::kReference}},
              "fast: fixed-step RK4; reference: error-controlled RK-Merson 1e-8, ~7x the cost")
      .integer("physics_substeps", &c.physics_substeps, 1, 1000,
               "fast: RK4 steps per tick (error ~1/substeps^4; more below ~100 Hz)");
  return s;
}

Schema wind_schema(WindConfig& c) {
  Schema s("wind");
  s.vector("mean_mps", &c.mean_mps, -50.0, 50.0, "m/s", "constant wind, world frame")
      .number("gust_sigma_mps", &c.gust_sigma_mps, 0.0, 20.0, "m/s",
              "Dryden turbulence intensity per axis (0: no gusts)")
      .number("length_horizontal_m", &c.length_horizontal_m, 0.1, 2000.0, "m",
              "Dryden length scale L_u = L_v")
      .number("length_vertical_m", &c.length_vertical_m, 0.1, 2000.0, "m",
              "Dryden length scale L_w")
      .integer("seed", &c.seed, 0, 4294967295.0, "seed of the gusts");
  return s;
}

Schema world_schema(WorldConfig& c) {
  Schema s("world");
  s.number("resolution", &c.resolution_m, 0.005, 2.0, "m", "OcTree voxel size")
      .text("map_file", &c.map_file, "an existing .bt or .ot map instead of primitives")
      .integer("max_voxels", &c.max_voxels, 1000, 4e9,
               "the most voxels the obstacles may rasterise (about 50 bytes each while the map "
               "is built): a world beyond it is refused before any service starts");
  return s;
}

Schema obstacle_schema(Obstacle& o, const std::string& where) {
  Schema s(where);
  s.choice("type", &o.kind,
           {{"box", Obstacle::Kind::kBox},
            {"cylinder", Obstacle::Kind::kCylinder},
            {"wall", Obstacle::Kind::kWall}},
           "primitive kind");
  switch (o.kind) {
    case Obstacle::Kind::kBox:
      s.vector("center", &o.center_m, -1e4, 1e4, "m", "box centre, world frame")
          .vector("size", &o.size_m, 0.01, 1e3, "m", "box edges x, y, z")
          .number("yaw", &o.yaw_rad, -math::kPi, math::kPi, "rad", "box rotation about z");
      break;
    case Obstacle::Kind::kCylinder: {
      s.vector("center", &o.base_m, -1e4, 1e4, "m", "base centre x, y (on the ground)")
          .number("radius", &o.radius_m, 0.01, 1e3, "m", "cylinder radius")
          .number("height", &o.height_m, 0.01, 1e3, "m", "cylinder height from the ground");
      break;
    }
    case Obstacle::Kind::kWall:
      s.vector("from", &o.from_m, -1e4, 1e4, "m", "segment start x, y")
          .vector("to", &o.to_m, -1e4, 1e4, "m", "segment end x, y")
          .number("thickness", &o.thickness_m, 0.01, 100.0, "m", "wall thickness")
          .number("height", &o.height_m, 0.01, 1e3, "m", "wall height from the ground");
      break;
  }
  return s;
}

std::string stem_of(const std::string& path) {
  std::string base = path.substr(path.find_last_of('/') + 1);
  const auto dot = base.find_last_of('.');
  return dot == std::string::npos ? base : base.substr(0, dot);
}

Schema walker_schema(Walker& w, const std::string& where) {
  Schema s(where);
  s.number("radius", &w.radius_m, 0.05, 10.0, "m", "cylinder radius")
      .number("height", &w.height_m, 0.1, 10.0, "m", "cylinder height from the ground")
      .number("speed", &w.speed_mps, 0.0, 20.0, "m/s", "walking speed along its path")
      .choice("mode", &w.mode,
              {{"loop", Walker::Mode::kLoop},
               {"back_and_forth", Walker::Mode::kBackAndForth},
               {"random", Walker::Mode::kRandom}},
              "loop, back_and_forth between the ends, or random between drawn points")
      .number("start", &w.start_s, 0.0, 1e6, "s", "stands at its first waypoint until then")
      .integer("seed", &w.seed, 0, 4294967295.0, "random: seed of its points")
      .vector("bounds", &w.bounds_m, -1e4, 1e4, "m", "random: xmin xmax ymin ymax");
  return s;
}

// world.walkers: [{radius, height, speed, mode, waypoints: [[x, y], ...], start, seed, bounds}]
void load_walkers(const YAML::Node& walkers, const std::string& file, WorldConfig& world) {
  if (!walkers.IsSequence()) throw ParamError(file + ": world.walkers: expected a list of walkers");
  std::size_t i = 0;
  for (auto it = walkers.begin(); it != walkers.end(); ++it, ++i) {
    const std::string where = "world.walkers[" + std::to_string(i) + "]";
    const YAML::Node w = *it;
    if (!w.IsMap()) throw ParamError(file + ": " + where + ": expected a map");
    Walker walker;
    YAML::Node rest = YAML::Clone(w);
    const YAML::Node points = w["waypoints"];
    if (!points || !points.IsSequence() || points.size() == 0) {
      throw ParamError(file + ": " + where + ".waypoints: expected a list of [x, y] points");
    }
    rest.remove("waypoints");
    for (std::size_t j = 0; j < points.size(); ++j) {
      const YAML::Node p = points[j];
      const std::string at = where + ".waypoints[" + std::to_string(j) + "]";
      if (!p.IsSequence() || p.size() != 2) {
        throw ParamError(file + ": " + at + ": expected [x, y]");
      }
      std::array<double, 2> xy{};
      for (std::size_t k = 0; k < 2; ++k) {
        double v = 0.0;
        if (!YAML::convert<double>::decode(p[k], v) || !std::isfinite(v) || std::abs(v) > 1e4) {
          throw ParamError(file + ": " + at + ": " + (p[k].IsScalar() ? p[k].Scalar() : "?") +
                           " is not a coordinate in [-1e4, 1e4] m");
        }
        xy[k] = v;
      }
      walker.waypoints_m.push_back(xy);
    }
    walker_schema(walker, where).apply(rest, file);
    const auto& b = walker.bounds_m;
    if (walker.mode == Walker::Mode::kRandom && (b[0] >= b[1] || b[2] >= b[3])) {
      throw ParamError(file + ": " + where + ".bounds must be xmin < xmax, ymin < ymax");
    }
    world.walkers.push_back(walker);
  }
  if (world.walkers.size() > 64) {
    throw ParamError(file + ": world.walkers: " + std::to_string(world.walkers.size()) +
                     " walkers, more than world/walkers carries (64)");
  }
}

Schema vehicle_spec_schema(VehicleSpec& v, std::uint32_t& follows, const std::string& where) {
  Schema s(where);
  s.integer("id", &v.id, 0, 1e9, "its DDS key, vehicle_id (default: run.vehicle_id + its index)")
      .vector("initial_position_m", &v.initial_position_m, -1e4, 1e4, "m",
              "start position, world frame (default: vehicle.initial_position_m)")
      .number("initial_yaw_rad", &v.initial_yaw_rad, -math::kPi, math::kPi, "rad",
              "start yaw (default: vehicle.initial_yaw_rad)")
      .integer("follows", &follows, 0, 1e9,
               "the id of a vehicle whose person it follows too (default: the first vehicle's)")
      .vector("formation_m", &v.formation_m, -100.0, 100.0, "m",
              "behind, left, up: added to its follow point, in the person's heading frame");
  return s;
}

// vehicles: [{id, initial_position_m, initial_yaw_rad, target: {...} | follows: ID, formation_m}]
// A vehicle with `target` follows a person of its own: the target section with those keys
// changed; any other follows the person of the vehicle `follows` names (default: the first).
void load_vehicles(const YAML::Node& node, const std::string& file, Scenario& s) {
  if (!node) return;
  const TargetConfig base = s.target;
  const VehicleSpec first = s.vehicle_spec(0);  // the list is still empty: vehicle: and run
  if (!node.IsSequence() || node.size() == 0) {
    throw ParamError(file + ": vehicles: expected a list of vehicles, at least one");
  }
  if (node.size() > 64) {
    throw ParamError(file + ": vehicles: " + std::to_string(node.size()) +
                     " vehicles, more than a run may have (64)");
  }
  std::vector<std::uint32_t> follows(node.size(), 0);
  for (std::size_t i = 0; i < node.size(); ++i) {
    const std::string where = "vehicles[" + std::to_string(i) + "]";
    const YAML::Node v = node[i];
    if (!v.IsMap()) throw ParamError(file + ": " + where + ": expected a map");
    VehicleSpec spec = first;
    spec.id = s.run.vehicle_id + static_cast<std::uint32_t>(i);
    YAML::Node rest = YAML::Clone(v);
    const bool own = static_cast<bool>(v["target"]);
    if (own) rest.remove("target");
    vehicle_spec_schema(spec, follows[i], where).apply(rest, file);
    if (own && follows[i] != 0) {
      throw ParamError(file + ": " + where +
                       ": both target and follows: a vehicle follows one person");
    }
    if (own || i == 0) {
      if (i == 0 && follows[i] != 0) {
        throw ParamError(file + ": " + where +
                         ".follows: the first vehicle follows the target "
                         "section's person (give it target: keys to change it)");
      }
      TargetConfig person = base;
      if (own) person_schema(person, where + ".target").apply(v["target"], file);
      if (i == 0) {
        s.target = person;
      } else {
        spec.person = s.people_count();
        s.more_people.push_back(person);
      }
    } else {
      follows[i] = follows[i] == 0 ? s.vehicles.front().id : follows[i];
    }
    for (const VehicleSpec& other : s.vehicles) {
      if (other.id == spec.id) {
        throw ParamError(file + ": " + where + ".id = " + std::to_string(spec.id) +
                         ": another vehicle has that id");
      }
    }
    s.vehicles.push_back(spec);
  }
  for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
    if (follows[i] == 0) continue;
    const std::string where = "vehicles[" + std::to_string(i) + "].follows";
    std::size_t j = 0;
    while (j < s.vehicles.size() && s.vehicles[j].id != follows[i]) ++j;
    if (j == s.vehicles.size()) {
      throw ParamError(file + ": " + where + " = " + std::to_string(follows[i]) +
                       ": no vehicle has that id");
    }
    if (follows[j] != 0) {
      throw ParamError(file + ": " + where + " = " + std::to_string(follows[i]) +
                       ": that vehicle follows another's person itself (name the one it follows)");
    }
    s.vehicles[i].person = s.vehicles[j].person;
  }
  s.run.vehicle_id = s.vehicles.front().id;
  s.vehicle.initial_position_m = s.vehicles.front().initial_position_m;
  s.vehicle.initial_yaw_rad = s.vehicles.front().initial_yaw_rad;
}

void load_world(const YAML::Node& node, const std::string& file, WorldConfig& world) {
  if (!node || node.IsNull()) return;
  YAML::Node scalars = YAML::Clone(node);
  // A default YAML::Node is a defined null node, true as a condition: whether the key is there
  // is kept apart (a world of walkers alone has no obstacles).
  YAML::Node obstacles;
  const bool has_obstacles = node.IsMap() && node["obstacles"];
  if (has_obstacles) {
    obstacles = node["obstacles"];
    scalars.remove("obstacles");
  }
  if (node.IsMap() && node["walkers"]) {
    load_walkers(node["walkers"], file, world);
    scalars.remove("walkers");
  }
  world_schema(world).apply(scalars, file);
  if (!has_obstacles) return;
  if (!obstacles.IsSequence()) {
    throw ParamError(file + ": world.obstacles: expected a list of obstacles");
  }
  std::size_t i = 0;
  for (auto it = obstacles.begin(); it != obstacles.end(); ++it, ++i) {
    const std::string where = "world.obstacles[" + std::to_string(i) + "]";
    const YAML::Node o = *it;
    if (!o.IsMap() || !o["type"]) {
      throw ParamError(file + ": " + where + ": expected a map with a type (box, cylinder, wall)");
    }
    Obstacle obstacle;
    // The type decides which keys exist: read it first, then validate the whole entry.
    Schema just_type(where);
    just_type.choice("type", &obstacle.kind,
                     {{"box", Obstacle::Kind::kBox},
                      {"cylinder", Obstacle::Kind::kCylinder},
                      {"wall", Obstacle::Kind::kWall}},
                     "primitive kind");
    // A copy of the type's text, not of its node: assigning a node of the document to another
    // node merges the whole document's memory into it, which made the load quadratic (4000
    // obstacles took 31 s to check, 10000 six minutes).
    YAML::Node type_only;
    const YAML::Node type = o["type"];
    if (type.IsScalar()) {
      type_only["type"] = type.Scalar();
    } else {
      type_only["type"] = type;  // refused below, naming it
    }
    just_type.apply(type_only, file);
    obstacle_schema(obstacle, where).apply(o, file);
    world.obstacles.push_back(obstacle);
  }
}

void load_services(const YAML::Node& node, const std::string& file, ServicesConfig& services) {
  if (!node || !node.IsMap()) {
    throw ParamError(file + ": services: expected a map of role: executable (roles: " +
                     table::role_list() + ")");
  }
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) throw ParamError(file + ": services: a role must be a name");
    const std::string role = kv.first.Scalar();
    if (table::role(role) == nullptr) {
      throw ParamError(file + ":" + std::to_string(kv.first.Mark().line + 1) + ": services." +
                       role + ": unknown role (roles: " + table::role_list() + ")");
    }
    if (!kv.second.IsScalar() || kv.second.Scalar().empty()) {
      throw ParamError(file + ": services." + role + ": expected an executable name");
    }
    if (services.has(role)) {
      throw ParamError(file + ":" + std::to_string(kv.first.Mark().line + 1) + ": services." +
                       role + ": duplicate role");
    }
    // A scenario is data, not code: it names only this project's executables. Any other
    // program plays a role only through deploy/run.sh --swap ROLE=PATH on the command line.
    const std::string exe = kv.second.Scalar();
    if (!table::is_our_executable(role, exe)) {
      throw ParamError(file + ":" + std::to_string(kv.second.Mark().line + 1) + ": services." +
                       role + " = " + exe + ": not one of this project's executables for " + role +
                       " (" + table::executables_of(role) +
                       "); run another program with deploy/run.sh --swap " + role + "=PATH");
    }
    services.executables[role] = exe;
  }
  for (const auto& r : table::roles()) {
    if (r.required && !services.has(std::string(r.name))) {
      throw ParamError(file + ": services." + std::string(r.name) +
                       ": missing (every run has it: " + std::string(r.meaning) + ")");
    }
  }
}

// A map file is read whole into memory by every service that builds the world: only a regular
// file, and at most this large (the largest map we ship or generate is a few MiB).
constexpr std::uintmax_t kMaxMapFileBytes = 256u * 1024u * 1024u;

// The voxels of an obstacle's axis-aligned bounding box at resolution res: what rasterising it
// visits, an upper bound of what it marks.
double bounding_voxels(const Obstacle& o, double res) {
  double x = 0.0, y = 0.0, z = 0.0;
  switch (o.kind) {
    case Obstacle::Kind::kBox: {
      const double c = std::abs(std::cos(o.yaw_rad)), s = std::abs(std::sin(o.yaw_rad));
      x = c * o.size_m[0] + s * o.size_m[1];
      y = s * o.size_m[0] + c * o.size_m[1];
      z = o.size_m[2];
      break;
    }
    case Obstacle::Kind::kCylinder:
      x = y = 2.0 * o.radius_m;
      z = o.height_m;
      break;
    case Obstacle::Kind::kWall:
      x = std::abs(o.to_m[0] - o.from_m[0]) + o.thickness_m;
      y = std::abs(o.to_m[1] - o.from_m[1]) + o.thickness_m;
      z = o.height_m;
      break;
  }
  return (x / res + 1.0) * (y / res + 1.0) * (z / res + 1.0);
}

void check_consistency(const Scenario& s) {
  const std::string& f = s.file;
  double voxels = 0.0;
  for (const Obstacle& o : s.world.obstacles) voxels += bounding_voxels(o, s.world.resolution_m);
  if (voxels > s.world.max_voxels) {
    throw ParamError(f + ": world.obstacles would rasterise about " + format_number(voxels) +
                     " voxels at world.resolution = " + format_number(s.world.resolution_m) +
                     " m, more than world.max_voxels = " + std::to_string(s.world.max_voxels) +
                     " (about 50 bytes each): a coarser resolution, smaller obstacles, or a "
                     "larger world.max_voxels");
  }
  if (!s.world.map_file.empty()) {
    const std::string& m = s.world.map_file;
    std::error_code error;
    const auto status = std::filesystem::status(m, error);
    if (error) {
      throw ParamError(f + ": world.map_file = " + m + ": cannot read it: " + error.message());
    }
    if (!std::filesystem::is_regular_file(status)) {
      throw ParamError(f + ": world.map_file = " + m +
                       ": not a regular file (an OctoMap .bt or .ot file)");
    }
    const std::uintmax_t bytes = std::filesystem::file_size(m, error);
    if (!error && bytes > kMaxMapFileBytes) {
      throw ParamError(f + ": world.map_file = " + m + ": " + std::to_string(bytes) +
                       " bytes, more than a map file may have (" +
                       std::to_string(kMaxMapFileBytes / (1024 * 1024)) + " MiB)");
    }
  }
  for (std::size_t i = 0; i < s.people_count(); ++i) {
    const auto& b = s.person(i).bounds_m;
    if (b[0] >= b[1] || b[2] >= b[3]) {
      throw ParamError(f + ": " + (i == 0 ? std::string("target") : "a vehicle's target") +
                       ".bounds = [" + format_number(b[0]) + ", " + format_number(b[1]) + ", " +
                       format_number(b[2]) + ", " + format_number(b[3]) +
                       "] must be xmin < xmax, ymin < ymax");
    }
  }
  const double hover_n = s.vehicle.mass_kg * math::kGravity;
  if (4.0 * s.vehicle.max_motor_thrust_n < 1.2 * hover_n) {
    throw ParamError(
        f + ": vehicle.max_motor_thrust_n = " + format_number(s.vehicle.max_motor_thrust_n) +
        " cannot lift vehicle.mass_kg = " + format_number(s.vehicle.mass_kg) +
        " (4 rotors need at least 1.2 m g = " + format_number(1.2 * hover_n) + " N)");
  }
  // The ground is the plane z = 0: a start below the feet' resting height is inside it.
  for (std::size_t i = 0; i < s.vehicle_count(); ++i) {
    const auto& p = s.vehicle_spec(i).initial_position_m;
    const std::string key =
        s.vehicles.empty() ? std::string("vehicle") : "vehicles[" + std::to_string(i) + "]";
    if (p[2] < s.vehicle.gear_height_m) {
      throw ParamError(f + ": " + key + ".initial_position_m z = " + format_number(p[2]) +
                       " is below the ground: at rest on the ground z is vehicle.gear_height_m = " +
                       format_number(s.vehicle.gear_height_m));
    }
    // Vehicles are obstacles to each other: two starting in contact would crash at tick 0.
    for (std::size_t j = 0; j < i; ++j) {
      const auto& q = s.vehicle_spec(j).initial_position_m;
      const double d = std::sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                 (p[2] - q[2]) * (p[2] - q[2]));
      if (d <= 2.0 * s.vehicle.radius_m) {
        throw ParamError(f + ": " + key + ".initial_position_m is " + format_number(d) +
                         " m from vehicles[" + std::to_string(j) +
                         "]'s: vehicles must start more than 2 vehicle.radius_m = " +
                         format_number(2.0 * s.vehicle.radius_m) + " m apart");
      }
    }
  }
  if (s.run.duration_s <= s.run.settle_s) {
    throw ParamError(f + ": run.duration_s = " + format_number(s.run.duration_s) +
                     " must be longer than run.settle_s = " + format_number(s.run.settle_s) +
                     " (the metrics skip the first settle_s: nothing would be measured)");
  }
  // Multi-rate: each service steps every period_ticks ticks, a whole number.
  for (const roles::Role& r : roles::all()) {
    const std::string role(r.name);
    const double rate = s.rate_hz(role);
    const double ratio = s.run.rate_hz / rate;
    if (std::abs(ratio - std::round(ratio)) > 1e-9 || ratio < 1.0) {
      throw ParamError(f + ": " + role + ".rate_hz = " + format_number(rate) +
                       " does not divide run.rate_hz = " + format_number(s.run.rate_hz) +
                       " into a whole number of ticks");
    }
  }
  // One vehicle, one radius: the metrics' clearance, the field's and the self-filter's agree.
  if (s.avoidance.drone_radius_m != s.vehicle.radius_m) {
    throw ParamError(f + ": avoidance.drone_radius = " + format_number(s.avoidance.drone_radius_m) +
                     " differs from vehicle.radius_m = " + format_number(s.vehicle.radius_m) +
                     ": both are the vehicle's radius (a safety margin belongs in "
                     "avoidance.influence or avoidance.d_on)");
  }
  if (s.sensors.self_radius_m > s.vehicle.radius_m) {
    throw ParamError(f + ": sensors.self_radius = " + format_number(s.sensors.self_radius_m) +
                     " is larger than vehicle.radius_m = " + format_number(s.vehicle.radius_m) +
                     ": the self-filter would hide obstacles touching the vehicle");
  }
  // Navigation sensors: each measurement falls on a sensors tick; the estimator steps on each IMU
  // sample and needs the IMU and a position fix.
  const double sensors_rate = s.rate_hz("sensors");
  for (const auto& [key, rate] :
       {std::pair<const char*, double>{"position_rate_hz", s.sensors.position_rate_hz},
        {"altimeter_rate_hz", s.sensors.altimeter_rate_hz}}) {
    if (rate <= 0.0) continue;
    const double ratio = sensors_rate / rate;
    if (std::abs(ratio - std::round(ratio)) > 1e-9 || ratio < 1.0) {
      throw ParamError(f + ": sensors." + key + " = " + format_number(rate) +
                       " does not divide the sensors' rate " + format_number(sensors_rate) +
                       " Hz into a whole number of ticks");
    }
  }
  // The EKF needs its sensors; the truth passed through (uav_estimator_truth) needs none.
  if (s.services.has("estimator") &&
      stem_of(s.services.executables.at("estimator")) != "uav_estimator_truth") {
    if (!s.services.has("sensors") || !s.sensors.imu || !(s.sensors.position_rate_hz > 0.0)) {
      throw ParamError(f +
                       ": services.estimator needs services.sensors with sensors.imu: true "
                       "and sensors.position_rate_hz > 0 (it fuses the IMU and a fix)");
    }
    if (s.rate_hz("estimator") != sensors_rate) {
      throw ParamError(f + ": estimator.rate_hz = " + format_number(s.rate_hz("estimator")) +
                       " differs from the sensors' rate " + format_number(sensors_rate) +
                       " Hz: the estimator steps on each IMU sample");
    }
    if (s.estimator.history_s + 1e-12 < s.sensors.position_latency_s) {
      throw ParamError(f + ": estimator.history_s = " + format_number(s.estimator.history_s) +
                       " is shorter than sensors.position_latency_s = " +
                       format_number(s.sensors.position_latency_s) + ": no fix could be fused");
    }
  }
  if (s.services.has("sensors") && s.world.empty()) {
    throw ParamError(f + ": services.sensors is named but the world has no obstacles or map_file");
  }
  for (std::size_t p = 0; p < s.people_count(); ++p) {
    if (s.person(p).kind == TargetKind::kPlanner && !s.services.has("world")) {
      throw ParamError(f + ": target.type = planner needs the map of services.world, and the " +
                       "world has no obstacles or map_file");
    }
  }
  // Each role's own checks across its section's keys.
  for (const roles::Role& r : roles::all()) {
    for (const roles::Section& section : r.sections) {
      if (section.check) section.check(s);
    }
  }
}

}  // namespace

std::int64_t RunConfig::ticks() const { return std::llround(duration_s * rate_hz); }

double Scenario::rate_hz(const std::string& role) const {
  double rate = 0.0;
  if (const roles::Role* r = roles::find(role)) {
    for (const roles::Section& section : r->sections) {
      if (section.rate_hz) rate = section.rate_hz(*this);
    }
  }
  return rate > 0.0 ? rate : run.rate_hz;
}

std::uint32_t Scenario::period_ticks(const std::string& role) const {
  return static_cast<std::uint32_t>(std::llround(run.rate_hz / rate_hz(role)));
}

void Scenario::emit(ValueSink& sink) const {
  Scenario c = *this;  // the schemas bind to mutable fields
  auto section = [&sink](const Schema& schema) {
    sink.open_map(schema.section());
    schema.emit(sink);
    sink.close();
  };
  section(run_schema(c.run));
  section(vehicle_schema(c.vehicle));
  for (const roles::Role& r : roles::all()) {
    for (const roles::Section& role_section : r.sections) section(role_section.schema(c));
  }
  section(wind_schema(c.wind));
  sink.open_map("world");
  world_schema(c.world).emit(sink);
  sink.open_list("obstacles");
  for (Obstacle& o : c.world.obstacles) {
    sink.open_map("");
    obstacle_schema(o, "world.obstacles").emit(sink);
    sink.close();
  }
  sink.close();
  sink.open_list("walkers");
  for (Walker& w : c.world.walkers) {
    sink.open_map("");
    walker_schema(w, "world.walkers").emit(sink);
    sink.open_list("waypoints");
    for (const auto& p : w.waypoints_m) sink.numbers("", p.data(), p.size());
    sink.close();
    sink.close();
  }
  sink.close();
  sink.close();
  sink.open_map("services");
  for (const auto& [role, executable] : c.services.executables) sink.text(role, executable);
  sink.close();
  // Every vehicle of the run (one without a vehicles: list) with the person it follows.
  sink.open_list("vehicles");
  for (std::size_t i = 0; i < c.vehicle_count(); ++i) {
    const VehicleSpec v = c.vehicle_spec(i);
    sink.open_map("");
    sink.integer("id", v.id);
    sink.numbers("initial_position_m", v.initial_position_m.data(), 3);
    sink.number("initial_yaw_rad", v.initial_yaw_rad);
    sink.integer("person", v.person);
    sink.numbers("formation_m", v.formation_m.data(), 3);
    sink.close();
  }
  sink.close();
  sink.open_list("people");  // person 0 is the target section
  for (std::size_t p = 0; p < c.people_count(); ++p) {
    TargetConfig person = c.person(p);
    sink.open_map("");
    person_schema(person, "people").emit(sink);
    sink.close();
  }
  sink.close();
}

std::vector<std::string> Scenario::warnings() const {
  std::vector<std::string> out;
  if (wind.enabled() && !vehicle.feels_air()) {
    out.push_back(file + ": the wind section sets wind.mean_mps = [" +
                  format_number(wind.mean_mps[0]) + ", " + format_number(wind.mean_mps[1]) + ", " +
                  format_number(wind.mean_mps[2]) +
                  "] and wind.gust_sigma_mps = " + format_number(wind.gust_sigma_mps) +
                  ", but the vehicle has no term the air acts through (vehicle.drag_quadratic, "
                  "drag_linear, rotor_drag_kd, rotor_drag_kz, translational_lift_kh and "
                  "flapping_moment_kflap are all 0): the wind changes nothing (set them, or "
                  "vehicle.preset: hummingbird)");
  }
  return out;
}

void VehicleConfig::apply_preset(Preset p) {
  preset = p;
  if (p == Preset::kHummingbird) {
    // RotorPy's AscTec Hummingbird (rotorpy/vehicles/hummingbird_params.py).
    mass_kg = 0.500;
    inertia_kgm2 = {3.65e-3, 3.68e-3, 7.03e-3};
    arm_length_m = 0.17;
    thrust_coefficient = 5.57e-06;
    torque_coefficient = 1.36e-07;
    max_motor_thrust_n = thrust_coefficient * 1500.0 * 1500.0;  // rotor_speed_max 1500 rad/s
    drag_quadratic = {0.5e-2, 0.5e-2, 1e-2};
    rotor_drag_kd = 1.19e-04;
    rotor_drag_kz = 2.32e-04;
    translational_lift_kh = 3.39e-3;
    flapping_moment_kflap = 0.0;
    motor_time_constant_s = 0.005;
    rotor_radius_m = 0.10;
  } else if (p == Preset::kCrazyflie) {
    // RotorPy's Crazyflie 2.0 (rotorpy/vehicles/crazyflie_params.py; Forster 2015).
    mass_kg = 0.03;
    // RotorPy's Izz, 2.89e-5, exceeds Ixx + Iyy, which no rigid body can (Izz <= Ixx + Iyy): the
    // nearest inertia a body can have, a flat plate's.
    inertia_kgm2 = {1.43e-5, 1.43e-5, 1.43e-5 + 1.43e-5};
    arm_length_m = 0.043;
    thrust_coefficient = 2.3e-08;
    torque_coefficient = 7.8e-10;
    max_motor_thrust_n = thrust_coefficient * 2500.0 * 2500.0;  // rotor_speed_max 2500 rad/s
    drag_quadratic = {0.0, 0.0, 0.0};
    rotor_drag_kd = 10.2506e-07;
    rotor_drag_kz = 7.553e-07;
    translational_lift_kh = 0.0;
    flapping_moment_kflap = 0.0;
    motor_time_constant_s = 0.072;
    rotor_radius_m = 0.0225;  // not in RotorPy's file: Bitcraze's 45 mm propeller
  }
}

bool Scenario::writes_topic(std::string_view topic) const {
  if (topic == "sim/hello") return true;
  if (topic == "sim/ack/observer") return run.observers > 0;
  if (topic == "world/wind" && !wind.enabled()) return false;
  if (topic == "sensors/imu" && !sensors.imu) return false;
  if (topic == "sensors/position" && !(sensors.position_rate_hz > 0.0)) return false;
  if (topic == "sensors/altimeter" && !(sensors.altimeter_rate_hz > 0.0)) return false;
  for (const roles::Role& r : roles::all()) {
    if (!services.has(std::string(r.name))) continue;
    for (const table::TopicRow& row : r.topics) {
      if (row.name == topic) return true;
    }
  }
  return false;
}

VehicleSpec Scenario::vehicle_spec(std::size_t i) const {
  if (!vehicles.empty()) return vehicles.at(i);
  if (i != 0) throw std::out_of_range("a run of one vehicle has no vehicle " + std::to_string(i));
  VehicleSpec v;
  v.id = run.vehicle_id;
  v.initial_position_m = vehicle.initial_position_m;
  v.initial_yaw_rad = vehicle.initial_yaw_rad;
  return v;
}

std::size_t Scenario::vehicle_index(std::uint32_t id) const {
  for (std::size_t i = 0; i < vehicle_count(); ++i) {
    if (vehicle_spec(i).id == id) return i;
  }
  throw ParamError(file + ": the run has no vehicle " + std::to_string(id));
}

VehicleConfig Scenario::vehicle_of(std::size_t i) const {
  VehicleConfig c = vehicle;
  const VehicleSpec v = vehicle_spec(i);
  c.initial_position_m = v.initial_position_m;
  c.initial_yaw_rad = v.initial_yaw_rad;
  return c;
}

ControllerConfig Scenario::controller_of(std::size_t i) const {
  ControllerConfig c = controller;
  const auto f = vehicle_spec(i).formation_m;
  c.follow_distance_m += f[0];
  c.lateral_offset_m += f[1];
  c.height_m += f[2];
  return c;
}

SensorsConfig Scenario::sensors_of(std::size_t i) const {
  SensorsConfig c = sensors;
  c.noise_seed += static_cast<std::uint32_t>(i);
  return c;
}

DetectorConfig Scenario::detector_of(std::size_t i) const {
  DetectorConfig c = detector;
  c.seed += static_cast<std::uint32_t>(i);
  return c;
}

Scenario Scenario::parse(const std::string& text, const std::string& file) {
  // Anything yaml-cpp throws beyond the syntax (a conversion the checks above missed) is still a
  // refusal naming the file, never an escaping exception (found by tests/fuzz/fuzz_scenario).
  try {
    return parse_checked(text, file);
  } catch (const YAML::Exception& e) {
    throw ParamError(file + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
}

Scenario Scenario::parse_checked(const std::string& text, const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ParamError(file + ":" + std::to_string(e.mark.line + 1) + ": not valid YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ParamError(file + ": expected a map of sections at the top level");
  Scenario s;
  s.file = file;
  s.run.name = stem_of(file);
  // The sections of no role, and each role's (uav/roles.hpp).
  std::vector<std::string> sections = {"run", "vehicle"};
  for (const roles::Role& r : roles::all()) {
    for (const roles::Section& section : r.sections) sections.emplace_back(section.name);
  }
  for (const char* other : {"wind", "world", "services", "vehicles"}) sections.emplace_back(other);
  std::map<std::string, int> seen;  // section -> line, to refuse a section given twice
  for (const auto& kv : root) {
    if (!kv.first.IsScalar()) throw ParamError(file + ": a section name must be a name");
    const std::string key = kv.first.Scalar();
    const int line = kv.first.Mark().line + 1;
    if (const auto [first, fresh] = seen.emplace(key, line); !fresh) {
      throw ParamError(file + ":" + std::to_string(line) + ": " + key +
                       ": duplicate section (first at line " + std::to_string(first->second) + ")");
    }
    if (std::find(sections.begin(), sections.end(), key) == sections.end()) {
      std::string known;
      for (const std::string& k : sections) known += (known.empty() ? "" : ", ") + k;
      throw ParamError(file + ":" + std::to_string(kv.first.Mark().line + 1) + ": " + key +
                       ": unknown section (sections: " + known + ")");
    }
  }
  run_schema(s.run).apply(root["run"], file);
  {
    // The preset first, then every key of the section over it.
    VehicleConfig probe = s.vehicle;
    vehicle_schema(probe).apply(root["vehicle"], file);
    s.vehicle.apply_preset(probe.preset);
    vehicle_schema(s.vehicle).apply(root["vehicle"], file);
  }
  for (const roles::Role& r : roles::all()) {
    for (const roles::Section& section : r.sections) {
      section.schema(s).apply(root[std::string(section.name)], file);
    }
  }
  wind_schema(s.wind).apply(root["wind"], file);
  load_world(root["world"], file, s.world);
  load_services(root["services"], file, s.services);
  // The world role plays a world with obstacles, a map file or walkers unless the scenario names
  // another executable for it: every scenario written before the role existed still runs.
  if (!s.services.has("world") && (!s.world.empty() || !s.world.walkers.empty())) {
    s.services.executables["world"] = std::string(table::role("world")->executable);
  }
  load_vehicles(root["vehicles"], file, s);
  check_consistency(s);
  return s;
}

Scenario Scenario::load(const std::string& path) {
  // A directory, a device or a pipe is no scenario (/dev/zero would be read for ever), and a
  // file that cannot be opened says why (a symlink loop, the permissions).
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (error) throw ParamError(path + ": cannot open the scenario file: " + error.message());
  if (std::filesystem::is_directory(status)) {
    throw ParamError(path + ": a directory, not a scenario file");
  }
  if (!std::filesystem::is_regular_file(status)) {
    throw ParamError(path + ": not a regular file (a scenario is a YAML file)");
  }
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) {
    throw ParamError(path + ": cannot open the scenario file: " + std::strerror(errno));
  }
  // A scenario is a page of YAML; a huge file is a mistake, and parsing it could exhaust memory.
  constexpr std::streamoff kMaxBytes = 16 * 1024 * 1024;
  if (in.tellg() > kMaxBytes) {
    throw ParamError(path + ": " + std::to_string(static_cast<long long>(in.tellg())) +
                     " bytes, more than a scenario file may have (16 MiB)");
  }
  in.seekg(0);
  std::stringstream buffer;
  buffer << in.rdbuf();
  return parse(buffer.str(), path);
}

std::string describe_parameters() {
  Scenario s;
  std::string out;
  out += run_schema(s.run).describe();
  out += vehicle_schema(s.vehicle).describe();
  for (const roles::Role& r : roles::all()) {
    for (const roles::Section& section : r.sections) out += section.schema(s).describe();
  }
  out += wind_schema(s.wind).describe();
  out += world_schema(s.world).describe();
  return out;
}

}  // namespace uav
