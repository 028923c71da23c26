#include "uav/topic_table.hpp"

#include <stdexcept>

namespace uav::table {

const std::vector<TopicRow>& topics() {
  // clang-format off
  static const std::vector<TopicRow> rows = {
    {"sim/clock", "uav::msg::SimClock", "control", "control", "record", false,
     "the tick: index, simulation time, mode; end_of_run closes the run"},
    {"sim/end", "uav::msg::SimEnd", "latched", "latched", "record_latched", true,
     "the end of the run, once (the services that need no per-tick clock read this)"},
    {"vehicle/state", "uav::msg::VehicleState", "control", "control", "record", false,
     "ground truth 12-state of the rigid body at the tick"},
    {"sim/events", "uav::msg::SimEvent", "control", "control", "record", false,
     "start, end, motors cut, faults; contacts (crash, touchdown) with what was hit, which, speed, "
     "clearance and position as fields"},
    // One ack topic per role that answers (ack_topic()): the permissions of DDS Security let a
    // role write only its own, so no role can answer in another's name.
    {"sim/ack/world", "uav::msg::LockstepAck", "handshake", "handshake", "record_handshake",
     false, "the world's readiness answer (its ticks are answered by world/walkers)"},
    {"sim/ack/sensors", "uav::msg::LockstepAck", "handshake", "handshake", "record_handshake",
     false, "the sensors' lockstep answers: tick -1 is ready, tick k is done"},
    {"sim/ack/target", "uav::msg::LockstepAck", "handshake", "handshake", "record_handshake",
     false, "the target's lockstep answers"},
    {"sim/ack/avoidance", "uav::msg::LockstepAck", "handshake", "handshake", "record_handshake",
     false, "the avoidance's lockstep answers"},
    {"sim/ack/controller", "uav::msg::LockstepAck", "handshake", "handshake", "record_handshake",
     false, "the controller's lockstep answers"},
    {"sim/ack/estimator", "uav::msg::LockstepAck", "handshake", "handshake", "record_handshake",
     false, "the estimator's readiness answer (its ticks are answered by vehicle/estimate)"},
    {"sim/ack/detector", "uav::msg::LockstepAck", "handshake", "handshake", "record_handshake",
     false, "the detector's readiness answer (its ticks are answered by sensors/detections)"},
    {"sim/ack/tracker", "uav::msg::LockstepAck", "handshake", "handshake", "record_handshake",
     false, "the tracker's readiness answer (its ticks are answered by target/estimate)"},
    {"sim/ack/recorder", "uav::msg::LockstepAck", "handshake", "handshake", "record_handshake",
     false, "the recorder's readiness answer (tick -1)"},
    {"sim/ack/observer", "uav::msg::LockstepAck", "handshake", "handshake", "record_handshake",
     false, "the observers' readiness answers (tick -1), each naming its observer"},
    {"sim/hello", "uav::msg::ServiceHello", "lifecycle", "lifecycle", "lifecycle", true,
     "a service's ports and type hashes; at the end, its sample counts"},
    {"world/octomap", "uav::msg::OctomapMsg", "latched", "latched", "record_latched", true,
     "the static world: the obstacle map (OctoMap binary), once before readiness"},
    {"sensors/proximity", "uav::msg::Proximity", "control", "watched", "record", false,
     "the eight beams cast from the state of the tick"},
    {"sensors/imu", "uav::msg::ImuSample", "control", "control", "record", false,
     "IMU: mean specific force and body rate over the sensors step, with noise and bias"},
    {"sensors/position", "uav::msg::PositionFix", "control", "control", "record", false,
     "position fix at its own rate, with noise, carrying the time it was measured"},
    {"sensors/altimeter", "uav::msg::AltimeterSample", "control", "control", "record", false,
     "height above the ground at its own rate, with noise"},
    {"world/wind", "uav::msg::WindState", "control", "control", "record", false,
     "the wind the dynamics applies: mean plus Dryden gusts, world frame"},
    {"vehicle/estimate", "uav::msg::VehicleEstimate", "control", "control", "record", false,
     "the estimator's pose, velocity and covariance: what the controller flies on"},
    {"sensors/detections", "uav::msg::TargetDetections", "control", "control", "record", false,
     "the detector's frames: bearings and ranges of what it saw, never the truth"},
    {"target/estimate", "uav::msg::TargetTrack", "control", "watched", "record", false,
     "the tracker's person: what the controller follows when the run has a tracker"},
    {"world/walkers", "uav::msg::WalkerStates", "control", "control", "record", false,
     "the moving obstacles at the tick (empty without walkers): the world's answer"},
    {"target/path", "uav::msg::TargetPath", "latched", "latched", "record_latched", true,
     "the path the person walks"},
    {"target/state", "uav::msg::TargetState", "control", "watched", "record", false,
     "the person at the tick"},
    {"avoidance/command", "uav::msg::AvoidanceCommand", "control", "watched", "record", false,
     "the vortex field's force and its parts"},
    {"control/motors", "uav::msg::MotorCommand", "control", "watched", "record", false,
     "the four rotor thrusts"},
    {"control/debug", "uav::msg::ControlDebug", "telemetry", "telemetry", "record", false,
     "setpoint, errors, attitude commands, torques"},
    {"control/status", "uav::msg::ControlStatus", "telemetry", "telemetry", "record", false,
     "the failsafe stage and why"},
  };
  // clang-format on
  return rows;
}

const TopicRow& topic(std::string_view name) {
  for (const auto& r : topics()) {
    if (r.name == name) return r;
  }
  throw std::out_of_range("no topic '" + std::string(name) + "' in the topic table");
}

std::string ack_topic(std::string_view service) {
  return "sim/ack/" + std::string(is_observer(service) ? "observer" : service);
}

std::vector<std::string> ack_topics() {
  std::vector<std::string> out;
  for (const auto& r : topics()) {
    if (r.type == kAckType) out.emplace_back(r.name);
  }
  return out;
}

std::vector<std::string> in_process_topics() {
  std::vector<std::string> out;
  for (const auto& r : topics()) {
    if (!r.latched && (r.lockstep == "control" || r.lockstep == "telemetry")) {
      out.emplace_back(r.name);
    }
  }
  return out;
}

std::string_view profile(const TopicRow& row, bool realtime) {
  return realtime ? row.realtime : row.lockstep;
}

std::string_view view_profile(const TopicRow& row) {
  if (row.name == "sim/hello") return row.lockstep;
  return row.latched ? "latched" : "view";
}

const std::vector<RoleRow>& roles() {
  // clang-format off
  static const std::vector<RoleRow> rows = {
    {"recorder", "uav_recorder", "", false, false, "records every topic, computes metrics.json"},
    // Implied by a world with obstacles, a map file or walkers (Scenario's loader).
    {"world", "uav_world", "uav_world_shadow", false, true,
     "the world: the obstacle map (world/octomap) and the walkers of each tick (world/walkers)"},
    {"sensors", "uav_sensors", "", false, true, "the eight proximity beams over the world's map and walkers"},
    {"target", "uav_target_scripted", "uav_target_planner", false, true,
     "the walking person: scripted line or sine, or OMPL's RRT-Connect (uav_target_planner)"},
    {"estimator", "uav_estimator", "uav_estimator_truth", false, true,
     "error-state EKF over IMU, position fix and altimeter (uav_estimator_truth: the truth)"},
    {"detector", "uav_detector", "", false, true,
     "camera-like detector of the person: field of view, range, noise, occlusion"},
    {"tracker", "uav_tracker", "", false, true,
     "constant-velocity Kalman filter from detections to the person's track"},
    {"avoidance", "uav_avoidance", "", false, true, "the vortex potential field and its heuristics"},
    {"controller", "uav_controller", "", true, true, "cascaded follow controller and mixer"},
    {"dynamics", "uav_dynamics", "", true, false, "Simbody rigid body; the lockstep master"},
  };
  // clang-format on
  return rows;
}

const RoleRow* role(std::string_view name) {
  for (const auto& r : roles()) {
    if (r.name == name) return &r;
  }
  return nullptr;
}

bool is_our_executable(std::string_view role, std::string_view exe) {
  const RoleRow* r = table::role(role);
  return r != nullptr && !exe.empty() && (exe == r->executable || exe == r->others);
}

std::string executables_of(std::string_view role) {
  const RoleRow* r = table::role(role);
  if (r == nullptr) return {};
  std::string s(r->executable);
  if (!r->others.empty()) s += ", " + std::string(r->others);
  return s;
}

std::string role_list() {
  std::string s;
  for (const auto& r : roles()) s += (s.empty() ? "" : ", ") + std::string(r.name);
  return s;
}

bool per_vehicle(std::string_view topic) {
  return topic != "sim/clock" && topic != "sim/end" && topic != "sim/hello" &&
         topic.substr(0, 6) != "world/";
}

bool is_observer(std::string_view service) { return service.substr(0, 8) == "observer"; }

}  // namespace uav::table
