// Unit tests of libuav_common: ZYX Euler angles and W(eta), parameter validation, the shipped
// scenario files.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <stdexcept>
#include <thread>

#include "uav/fatal.hpp"
#include "uav/math.hpp"
#include "uav/roles.hpp"
#include "uav/scenario.hpp"
#include "uav/topic_table.hpp"
#include "uav/walkers.hpp"

namespace uav {
namespace {

using math::Vec3;

TEST(Math, EulerRoundTripAwayFromGimbalLock) {
  // GIVEN random ZYX angles with |pitch| < pi/2 WHEN turned into R and back THEN the same angles.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> a(-3.1, 3.1), p(-1.5, 1.5);
  for (int i = 0; i < 1000; ++i) {
    const Vec3 e(a(rng), p(rng), a(rng));
    const Vec3 back = math::euler_from_rotation(math::rotation_from_euler(e));
    EXPECT_NEAR((back - e).norm(), 0.0, 1e-9) << e.transpose();
  }
}

TEST(Math, RotationIsYawThenPitchThenRoll) {
  // GIVEN a pure yaw of 90 degrees WHEN the body x axis is mapped to the world THEN it points +y.
  const Vec3 x_world = math::body_to_world(Vec3(0, 0, math::kPi / 2), Vec3::UnitX());
  EXPECT_NEAR((x_world - Vec3::UnitY()).norm(), 0.0, 1e-12);
  // A positive pitch tilts the thrust axis (body z) toward +x: that is how pitch accelerates.
  const Vec3 z_pitch = math::body_to_world(Vec3(0, 0.3, 0), Vec3::UnitZ());
  EXPECT_GT(z_pitch.x(), 0.29);
  // A positive roll tilts body z toward -y.
  const Vec3 z_roll = math::body_to_world(Vec3(0.3, 0, 0), Vec3::UnitZ());
  EXPECT_LT(z_roll.y(), -0.29);
}

TEST(Math, EulerRatesMatrixInverse) {
  // GIVEN angles away from the singularity THEN W * W^-1 = I.
  const Vec3 e(0.4, -0.7, 2.0);
  const math::Mat3 product = math::euler_rates_matrix(e) * math::euler_rates_matrix_inverse(e);
  EXPECT_NEAR((product - math::Mat3::Identity()).norm(), 0.0, 1e-12);
}

TEST(Math, EulerRatesMatchFiniteDifferenceOfRotation) {
  // GIVEN a body rotating with constant body rate w WHEN R advances by exp(w dt) THEN the change
  // of the ZYX angles over dt matches W(eta) w (the kinematics the dynamics publishes).
  const Vec3 e(0.3, 0.5, -1.0), w(0.8, -0.4, 1.1);
  const double dt = 1e-6;
  const math::Mat3 r = math::rotation_from_euler(e);
  const math::Mat3 step = Eigen::AngleAxisd(w.norm() * dt, w.normalized()).toRotationMatrix();
  const Vec3 e_next = math::euler_from_rotation(r * step);
  const Vec3 fd = (e_next - e) / dt;
  EXPECT_NEAR((fd - math::euler_rates_matrix(e) * w).norm(), 0.0, 1e-5);
}

TEST(Math, WrapAngle) {
  EXPECT_NEAR(math::wrap_angle(3 * math::kPi / 2), -math::kPi / 2, 1e-12);
  EXPECT_NEAR(math::wrap_angle(-3 * math::kPi / 2), math::kPi / 2, 1e-12);
  EXPECT_NEAR(math::wrap_angle(math::kPi), math::kPi, 1e-12);
  EXPECT_NEAR(math::wrap_angle(0.25), 0.25, 1e-15);
}

const char* kMinimal = R"(
services: {dynamics: uav_dynamics, controller: uav_controller}
)";

std::string expect_refused(const std::string& yaml) {
  try {
    Scenario::parse(yaml, "bad.yaml");
  } catch (const ParamError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << yaml;
  return "";
}

TEST(Params, DefaultsLoad) {
  const Scenario s = Scenario::parse(kMinimal, "dir/minimal.yaml");
  EXPECT_EQ(s.run.name, "minimal");
  EXPECT_DOUBLE_EQ(s.controller.follow_distance_m, 1.2);
  EXPECT_DOUBLE_EQ(s.controller.height_m, 1.5);
}

TEST(Params, APresetSetsRotorPysAirframeAndTheSectionOverridesIt) {
  // GIVEN the Hummingbird preset with one key of the section set after it (and one before it:
  // the order in the file does not matter)
  const Scenario s = Scenario::parse(std::string(kMinimal) +
                                         "vehicle: {rotor_radius_m: 0.12, preset: hummingbird,\n"
                                         "          motor_time_constant_s: 0.01}\n",
                                     "hb.yaml");
  // THEN RotorPy's figures are set (hummingbird_params.py) but for the keys the file sets
  EXPECT_EQ(s.vehicle.preset, VehicleConfig::Preset::kHummingbird);
  EXPECT_EQ(s.vehicle.mass_kg, 0.5);
  EXPECT_EQ(s.vehicle.inertia_kgm2[2], 7.03e-3);
  EXPECT_EQ(s.vehicle.arm_length_m, 0.17);
  EXPECT_EQ(s.vehicle.thrust_coefficient, 5.57e-6);
  EXPECT_EQ(s.vehicle.translational_lift_kh, 3.39e-3);
  EXPECT_DOUBLE_EQ(s.vehicle.max_motor_thrust_n, 5.57e-6 * 1500.0 * 1500.0);
  EXPECT_EQ(s.vehicle.motor_time_constant_s, 0.01);
  EXPECT_EQ(s.vehicle.rotor_radius_m, 0.12);
  // AND the Crazyflie's, which the vehicle's limits admit (30 g)
  const Scenario cf =
      Scenario::parse(std::string(kMinimal) + "vehicle: {preset: crazyflie}\n", "cf.yaml");
  EXPECT_EQ(cf.vehicle.mass_kg, 0.03);
  EXPECT_EQ(cf.vehicle.motor_time_constant_s, 0.072);
  EXPECT_EQ(cf.vehicle.drag_quadratic[0], 0.0);
  // AND without a preset nothing of it is set
  const Scenario plain = Scenario::parse(kMinimal, "plain.yaml");
  EXPECT_EQ(plain.vehicle.preset, VehicleConfig::Preset::kNone);
  EXPECT_EQ(plain.vehicle.mass_kg, 1.0);
  EXPECT_FALSE(plain.vehicle.feels_air());
  // AND an unknown preset is refused naming the key and the choices
  const std::string e = expect_refused(std::string(kMinimal) + "vehicle: {preset: phantom}\n");
  EXPECT_NE(e.find("vehicle.preset"), std::string::npos) << e;
  EXPECT_NE(e.find("hummingbird"), std::string::npos) << e;
}

// Writes what a scenario emits as "path = value" lines, lists' items by index.
class LineSink final : public ValueSink {
 public:
  void number(const std::string& k, double v) override { line(k, format_number(v)); }
  void integer(const std::string& k, std::uint64_t v) override { line(k, std::to_string(v)); }
  void flag(const std::string& k, bool v) override { line(k, v ? "true" : "false"); }
  void text(const std::string& k, const std::string& v) override { line(k, v); }
  void numbers(const std::string& k, const double* v, std::size_t n) override {
    std::string s;
    for (std::size_t i = 0; i < n; ++i) s += (i ? " " : "") + format_number(v[i]);
    line(k, s);
  }
  void open_map(const std::string& k) override {
    path_.push_back(name(k));
    count_.push_back(-1);
  }
  void open_list(const std::string& k) override {
    path_.push_back(name(k));
    count_.push_back(0);
  }
  void close() override {
    path_.pop_back();
    count_.pop_back();
  }
  std::map<std::string, std::string> lines;

 private:
  // A key, or the next index in a list.
  std::string name(const std::string& k) {
    if (!count_.empty() && count_.back() >= 0) return std::to_string(count_.back()++);
    return k;
  }
  void line(const std::string& k, const std::string& v) {
    std::string p;
    for (const auto& part : path_) p += part + ".";
    lines[p + name(k)] = v;
  }
  std::vector<std::string> path_;
  std::vector<int> count_;  // per open level: -1 a map, else the next list index
};

TEST(Params, TheResolvedScenarioHasEveryKeyWithItsDefaultAndTheLists) {
  // GIVEN a scenario that sets a preset, two obstacles and a walker, and leaves the rest
  const Scenario s = Scenario::parse(std::string(kMinimal) +
                                         "vehicle: {preset: hummingbird}\n"
                                         "world:\n  obstacles:\n"
                                         "    - {type: box, center: [5, 0, 1], size: [1, 1, 2]}\n"
                                         "    - {type: cylinder, center: [8, 1], radius: 0.3, "
                                         "height: 2}\n"
                                         "  walkers:\n    - {speed: 0.5, waypoints: [[1, 2], "
                                         "[3, 4]]}\n",
                                     "resolved.yaml");
  // WHEN it is emitted
  LineSink sink;
  s.emit(sink);
  // THEN every section has its keys as in the file, the defaults and the preset's values set
  EXPECT_EQ(sink.lines.at("controller.follow_distance"), "1.2");
  EXPECT_EQ(sink.lines.at("vehicle.preset"), "hummingbird");
  EXPECT_EQ(sink.lines.at("vehicle.mass_kg"), "0.5");
  EXPECT_EQ(sink.lines.at("run.mode"), "lockstep");
  EXPECT_EQ(sink.lines.at("avoidance.hysteresis"), "true");
  // AND the lists: the obstacles with their own keys, the walker's waypoints, the services, the
  // one vehicle and its person
  EXPECT_EQ(sink.lines.at("world.obstacles.0.type"), "box");
  EXPECT_EQ(sink.lines.at("world.obstacles.1.radius"), "0.3");
  EXPECT_EQ(sink.lines.count("world.obstacles.2.type"), 0u);
  EXPECT_EQ(sink.lines.at("world.walkers.0.waypoints.1"), "3 4");
  EXPECT_EQ(sink.lines.at("services.controller"), "uav_controller");
  EXPECT_EQ(sink.lines.at("vehicles.0.id"), "1");
  EXPECT_EQ(sink.lines.at("people.0.speed"), "0.8");
}

TEST(Params, WindOnAVehicleWithoutDragIsWarnedOf) {
  // GIVEN wind on the ideal plant, which no air term lets act
  const Scenario bare = Scenario::parse(
      std::string(kMinimal) + "wind: {mean_mps: [0, 3, 0], gust_sigma_mps: 1.0}\n", "bare.yaml");
  // THEN one warning names the file, the wind and the keys that would let it act
  ASSERT_EQ(bare.warnings().size(), 1u);
  const std::string w = bare.warnings()[0];
  EXPECT_EQ(w.rfind("bare.yaml: ", 0), 0u) << w;
  EXPECT_NE(w.find("wind.mean_mps = [0, 3, 0]"), std::string::npos) << w;
  EXPECT_NE(w.find("vehicle.drag_quadratic"), std::string::npos) << w;
  EXPECT_NE(w.find("changes nothing"), std::string::npos) << w;
  // AND with any one air term, or without wind, there is none
  for (const char* vehicle : {"{rotor_drag_kd: 1.0e-4}", "{translational_lift_kh: 1.0e-3}",
                              "{drag_linear: [0, 0.1, 0]}", "{preset: hummingbird}"}) {
    const Scenario felt = Scenario::parse(
        std::string(kMinimal) + "vehicle: " + vehicle + "\nwind: {mean_mps: [0, 3, 0]}\n",
        "felt.yaml");
    EXPECT_TRUE(felt.warnings().empty()) << vehicle;
  }
  EXPECT_TRUE(Scenario::parse(kMinimal, "calm.yaml").warnings().empty());
}

TEST(Params, WithoutVehiclesARunHasOneFromVehicleAndRun) {
  const Scenario s = Scenario::parse(std::string(kMinimal) +
                                         "run: {vehicle_id: 7}\n"
                                         "vehicle: {initial_position_m: [1, 2, 0.3]}\n",
                                     "one.yaml");
  EXPECT_EQ(s.vehicle_count(), 1u);
  EXPECT_EQ(s.people_count(), 1u);
  EXPECT_EQ(s.vehicle_spec(0).id, 7u);
  EXPECT_DOUBLE_EQ(s.vehicle_of(0).initial_position_m[1], 2.0);
  EXPECT_EQ(s.vehicle_index(7), 0u);
  EXPECT_THROW(s.vehicle_index(8), ParamError);
}

TEST(Params, VehiclesHaveTheirStartsTheirPeopleAndFormations) {
  // GIVEN three vehicles: two with a person of their own, one following the first's in formation
  const Scenario s = Scenario::parse(std::string(kMinimal) + R"(
run: {vehicle_id: 4}
target: {type: line, speed: 0.5, start: [0, 0]}
controller: {follow_distance: 1.2, height: 1.5, lateral_offset: 0.1}
vehicles:
  - {initial_position_m: [-2, 0, 0.2]}
  - {id: 9, initial_position_m: [-2, 3, 0.2], target: {start: [0, 3], speed: 0.9}}
  - {initial_position_m: [-3, -1, 0.2], follows: 4, formation_m: [0.5, -1.0, 0.25]}
)",
                                     "team.yaml");
  // THEN ids default to run.vehicle_id plus the index, and the first's is the run's
  ASSERT_EQ(s.vehicle_count(), 3u);
  EXPECT_EQ(s.vehicle_spec(0).id, 4u);
  EXPECT_EQ(s.vehicle_spec(1).id, 9u);
  EXPECT_EQ(s.vehicle_spec(2).id, 6u);
  EXPECT_EQ(s.run.vehicle_id, 4u);
  // AND each has its start; the vehicle section's is the first's
  EXPECT_DOUBLE_EQ(s.vehicle_of(1).initial_position_m[1], 3.0);
  EXPECT_DOUBLE_EQ(s.vehicle.initial_position_m[0], -2.0);
  // AND vehicle 9 follows a person of its own, the target section with its keys changed
  EXPECT_EQ(s.people_count(), 2u);
  EXPECT_DOUBLE_EQ(s.target_of(1).speed_mps, 0.9);
  EXPECT_DOUBLE_EQ(s.target_of(1).start_m[1], 3.0);
  EXPECT_EQ(s.target_of(1).kind, TargetKind::kLine);
  EXPECT_DOUBLE_EQ(s.target_of(0).speed_mps, 0.5);
  // AND vehicle 6 follows vehicle 4's person at its formation offset
  EXPECT_EQ(s.vehicle_spec(2).person, 0u);
  EXPECT_DOUBLE_EQ(s.controller_of(2).follow_distance_m, 1.7);
  EXPECT_DOUBLE_EQ(s.controller_of(2).lateral_offset_m, 0.1 - 1.0);
  EXPECT_DOUBLE_EQ(s.controller_of(2).height_m, 1.75);
  EXPECT_DOUBLE_EQ(s.controller_of(0).follow_distance_m, 1.2);
  EXPECT_EQ(s.vehicle_index(9), 1u);
}

TEST(Params, BadVehiclesAreRefusedNamingTheVehicle) {
  const std::string base = std::string(kMinimal) + "vehicles:\n";
  const std::string a = "  - {initial_position_m: [0, 0, 0.2]}\n";
  // Two ids alike.
  std::string e = expect_refused(base + a + "  - {id: 1, initial_position_m: [0, 3, 0.2]}\n");
  EXPECT_NE(e.find("vehicles[1].id = 1"), std::string::npos) << e;
  // Following a vehicle that does not exist, or one that follows another.
  e = expect_refused(base + a + "  - {initial_position_m: [0, 3, 0.2], follows: 5}\n");
  EXPECT_NE(e.find("vehicles[1].follows = 5: no vehicle has that id"), std::string::npos) << e;
  e = expect_refused(base + a + "  - {initial_position_m: [0, 3, 0.2]}\n" +
                     "  - {initial_position_m: [0, 6, 0.2], follows: 2}\n");
  EXPECT_NE(e.find("vehicles[2].follows = 2"), std::string::npos) << e;
  // A person of its own and another's at once.
  e = expect_refused(base + a + "  - {initial_position_m: [0, 3, 0.2], follows: 1, target: {}}\n");
  EXPECT_NE(e.find("vehicles[1]: both target and follows"), std::string::npos) << e;
  // Starting in contact (0.5 m apart, two radii are 0.7 m), or below the ground.
  e = expect_refused(base + a + "  - {initial_position_m: [0, 0.5, 0.2]}\n");
  EXPECT_NE(e.find("vehicles[1].initial_position_m is 0.5 m from vehicles[0]"), std::string::npos)
      << e;
  e = expect_refused(base + a + "  - {initial_position_m: [0, 3, -1]}\n");
  EXPECT_NE(e.find("vehicles[1].initial_position_m z = -1"), std::string::npos) << e;
  // An unknown key of a vehicle, or of its target.
  e = expect_refused(base + "  - {initial_position_m: [0, 0, 0.2], speed: 3}\n");
  EXPECT_NE(e.find("vehicles[0].speed"), std::string::npos) << e;
  e = expect_refused(base + "  - {initial_position_m: [0, 0, 0.2], target: {sped: 3}}\n");
  EXPECT_NE(e.find("vehicles[0].target.sped"), std::string::npos) << e;
  // Not a list.
  e = expect_refused(std::string(kMinimal) + "vehicles: {id: 1}\n");
  EXPECT_NE(e.find("vehicles: expected a list"), std::string::npos) << e;
}

TEST(Params, OutOfRangeNamesFileKeyValueAndRange) {
  const std::string e = expect_refused(std::string(kMinimal) + "controller: {max_tilt: 2.5}\n");
  EXPECT_NE(e.find("bad.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("controller.max_tilt"), std::string::npos) << e;
  EXPECT_NE(e.find("2.5"), std::string::npos) << e;
  EXPECT_NE(e.find("[0.01, 1.2] rad"), std::string::npos) << e;
}

TEST(Params, EachKindOfBadValueIsRefusedWithItsKey) {
  struct Case {
    std::string yaml, key;
  };
  const std::vector<Case> cases = {
      {"run: {duration_s: abc}", "run.duration_s"},                 // not a number
      {"run: {duration_s: .nan}", "run.duration_s"},                // not finite
      {"run: {rate_hz: 5}", "run.rate_hz"},                         // below min
      {"run: {mode: fast}", "run.mode"},                            // not a choice
      {"run: {vehicle_id: 1.5}", "run.vehicle_id"},                 // not an integer
      {"run: {durration_s: 3}", "run.durration_s"},                 // unknown key (typo)
      {"vehicle: {inertia_kgm2: [1, 2]}", "vehicle.inertia_kgm2"},  // wrong length
      {"vehicle: {inertia_kgm2: [0.01, -1, 0.01]}", "vehicle.inertia_kgm2[1]"},
      {"controller: {velocity_feedforward: maybe}", "controller.velocity_feedforward"},
      {"avoidance: {d_on: 2.0, d_off: 1.0}", "avoidance.d_off"},  // inconsistent pair
      {"world: {obstacles: [{type: cone}]}", "world.obstacles[0].type"},
      {"world: {obstacles: [{type: box, radius: 1}]}", "world.obstacles[0].radius"},
      {"vehicle: {mass_kg: 10}", "vehicle.max_motor_thrust_n"},  // cannot lift
      {"targett: {}", "targett"},                                // unknown section
  };
  for (const auto& c : cases) {
    const std::string e = expect_refused(std::string(kMinimal) + c.yaml + "\n");
    EXPECT_NE(e.find(c.key), std::string::npos) << c.yaml << " -> " << e;
  }
  const std::string e1 = expect_refused("services: {dynamics: uav_dynamics, pilot: x}\n");
  EXPECT_NE(e1.find("services.pilot"), std::string::npos) << e1;
  const std::string e2 = expect_refused("services: {dynamics: uav_dynamics}\n");
  EXPECT_NE(e2.find("services.controller"), std::string::npos) << e2;
  const std::string e3 = expect_refused("run: [1, 2\n");
  EXPECT_NE(e3.find("not valid YAML"), std::string::npos) << e3;
}

TEST(Params, AScenarioIsDataNotCode) {
  // GIVEN a scenario that tries to run an arbitrary program as a role THEN it is refused, naming
  // the role, the value and the way to do it on purpose (--swap on the command line).
  const std::string e =
      expect_refused("services: {dynamics: /some/script.sh, controller: uav_controller}\n");
  EXPECT_NE(e.find("services.dynamics = /some/script.sh"), std::string::npos) << e;
  EXPECT_NE(e.find("--swap dynamics=PATH"), std::string::npos) << e;
  // Both target executables of the project are allowed.
  EXPECT_NO_THROW(
      Scenario::parse("services: {dynamics: uav_dynamics, controller: uav_controller, target: "
                      "uav_target_scripted}\n",
                      "ok.yaml"));
}

TEST(Params, ADuplicateKeyIsRefusedNamingBothLines) {
  // GIVEN a key given twice in a section WHEN loaded THEN refused: one of the two would silently
  // win
  const std::string e =
      expect_refused(std::string(kMinimal) + "run:\n  duration_s: 10\n  duration_s: 20\n");
  EXPECT_NE(e.find("run.duration_s"), std::string::npos) << e;
  EXPECT_NE(e.find("duplicate key"), std::string::npos) << e;
  const std::string e2 = expect_refused(std::string(kMinimal) + "run: {}\nrun: {}\n");
  EXPECT_NE(e2.find("duplicate section"), std::string::npos) << e2;
}

TEST(Params, ADurationNoLongerThanTheSettlingIsRefused) {
  // GIVEN duration <= settle THEN nothing would be measured: refused, naming both keys
  const std::string e =
      expect_refused(std::string(kMinimal) + "run: {duration_s: 4.0, settle_s: 5.0}\n");
  EXPECT_NE(e.find("run.duration_s"), std::string::npos) << e;
  EXPECT_NE(e.find("run.settle_s"), std::string::npos) << e;
}

TEST(Params, AHugeFileIsRefusedBeforeItIsParsed) {
  const std::string path = ::testing::TempDir() + "/huge.yaml";
  {
    std::ofstream f(path);
    const std::string line(1023, '#');
    for (int i = 0; i < 17 * 1024; ++i) f << line << "\n";  // 17 MiB of comments
  }
  try {
    Scenario::load(path);
    ADD_FAILURE() << "a 17 MiB file was loaded";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("16 MiB"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}

TEST(Params, TheEstimatorAndItsSensorsAreCheckedTogether) {
  // GIVEN a run with the EKF as its estimator
  const std::string base =
      "services: {dynamics: uav_dynamics, controller: uav_controller, sensors: uav_sensors, "
      "estimator: uav_estimator}\nworld: {obstacles: [{type: box, center: [5, 0, 1], size: [1, "
      "1, 2]}]}\n";
  // THEN it needs the IMU and a fix, naming the keys
  EXPECT_NE(expect_refused(base).find("sensors.imu"), std::string::npos);
  const std::string sensors = "sensors: {imu: true, position_rate_hz: 20";
  // AND a fix rate must divide the sensors' rate, the estimator step with the sensors, and its
  // history reach back as far as the fix's latency
  EXPECT_NE(expect_refused(base + "sensors: {imu: true, position_rate_hz: 30}\n")
                .find("sensors.position_rate_hz = 30"),
            std::string::npos);
  EXPECT_NE(expect_refused(base + sensors + "}\nestimator: {rate_hz: 50}\n")
                .find("estimator.rate_hz = 50"),
            std::string::npos);
  EXPECT_NE(
      expect_refused(base + sensors + ", position_latency_s: 0.8}\n").find("estimator.history_s"),
      std::string::npos);
  EXPECT_NO_THROW(Scenario::parse(base + sensors + "}\n", "ok.yaml"));
  // AND the truth passed through needs no sensors; unknown wind keys are refused
  EXPECT_NO_THROW(
      Scenario::parse("services: {dynamics: uav_dynamics, controller: uav_controller, estimator: "
                      "uav_estimator_truth}\n",
                      "truth.yaml"));
  EXPECT_NE(expect_refused(std::string(kMinimal) + "wind: {gust: 1}\n").find("gust"),
            std::string::npos);
  const Scenario w =
      Scenario::parse(std::string(kMinimal) + "wind: {mean_mps: [0, 3, 0]}\n", "w.yaml");
  EXPECT_TRUE(w.wind.enabled());
  EXPECT_FALSE(Scenario::parse(kMinimal, "calm.yaml").wind.enabled());
}

TEST(Walkers, WalkTheirPathsAtTheirSpeed) {
  // GIVEN a walker back and forth between (0, 0) and (4, 0) at 1 m/s from t = 1 s
  Walker w;
  w.speed_mps = 1.0;
  w.start_s = 1.0;
  w.waypoints_m = {{0.0, 0.0}, {4.0, 0.0}};
  const WalkerPath p(w);
  // THEN it stands until 1 s, walks out, turns at the end and walks back
  EXPECT_EQ(p.at(0.5).position_m, math::Vec2(0.0, 0.0));
  EXPECT_EQ(p.at(0.5).velocity_mps, math::Vec2::Zero());
  EXPECT_NEAR(p.at(3.0).position_m.x(), 2.0, 1e-12);
  EXPECT_NEAR(p.at(3.0).velocity_mps.x(), 1.0, 1e-12);
  EXPECT_NEAR(p.at(6.0).position_m.x(), 3.0, 1e-12);  // 5 m walked: 1 m back from the end
  EXPECT_NEAR(p.at(6.0).velocity_mps.x(), -1.0, 1e-12);
  // AND a loop closes back to the first point; a random walk is the same for the same seed
  w.mode = Walker::Mode::kLoop;
  w.waypoints_m = {{0.0, 0.0}, {2.0, 0.0}, {2.0, 2.0}};
  const WalkerPath loop(w);
  EXPECT_NEAR(
      (loop.at(1.0 + 2.0 + 2.0 + std::sqrt(8.0) + 0.5).position_m - math::Vec2(0.5, 0.0)).norm(),
      0.0, 1e-9);
  w.mode = Walker::Mode::kRandom;
  w.seed = 7;
  const WalkerPath r1(w), r2(w);
  EXPECT_EQ(r1.at(20.0).position_m, r2.at(20.0).position_m);
  w.seed = 8;
  EXPECT_NE(WalkerPath(w).at(20.0).position_m, r1.at(20.0).position_m);
  for (double t = 0.0; t < 200.0; t += 7.3) {
    const math::Vec2 q = r1.at(t).position_m;
    if (t > 30.0) {  // after its first leg from the first waypoint: inside its bounds
      EXPECT_GE(q.x(), w.bounds_m[0] - 1e-9);
      EXPECT_LE(q.x(), w.bounds_m[1] + 1e-9);
    }
  }
}

TEST(Walkers, RaysMeetTheirCylindersAndClearanceIsToTheSurface) {
  Walker w;
  w.radius_m = 0.3;
  w.height_m = 1.8;
  w.speed_mps = 0.0;
  w.waypoints_m = {{3.0, 0.0}};
  const std::vector<WalkerPath> ws = {WalkerPath(w)};
  // A horizontal ray at 1.5 m enters the cylinder at x = 2.7; one above its top misses.
  const auto hit = cast_walkers(ws, 0.0, math::Vec3(0, 0, 1.5), math::Vec3(1, 0, 0), 0.0, 10.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->range_m, 2.7, 1e-12);
  EXPECT_FALSE(cast_walkers(ws, 0.0, math::Vec3(0, 0, 2.0), math::Vec3(1, 0, 0), 0.0, 10.0));
  EXPECT_FALSE(cast_walkers(ws, 0.0, math::Vec3(0, 0, 1.5), math::Vec3(1, 0, 0), 0.0, 2.5));
  EXPECT_FALSE(cast_walkers(ws, 0.0, math::Vec3(0, 0, 1.5), math::Vec3(0, 1, 0), 0.0, 10.0));
  // Clearance: beside, above and inside.
  EXPECT_NEAR(*walker_clearance(ws, 0.0, math::Vec3(1.0, 0.0, 1.0)), 1.7, 1e-12);
  EXPECT_NEAR(*walker_clearance(ws, 0.0, math::Vec3(3.0, 0.0, 2.3)), 0.5, 1e-12);
  EXPECT_LT(*walker_clearance(ws, 0.0, math::Vec3(3.1, 0.0, 1.0)), 0.0);
  EXPECT_FALSE(walker_clearance({}, 0.0, math::Vec3::Zero()).has_value());
}

TEST(Walkers, TheNearestWalkerIsNamedByItsIndex) {
  // GIVEN three standing walkers at x = 0, 3 and 6 (the third as near as the second to x = 4.5)
  std::vector<WalkerPath> ws;
  for (double x : {0.0, 3.0, 6.0}) {
    Walker w;
    w.radius_m = 0.3;
    w.height_m = 1.8;
    w.waypoints_m = {{x, 0.0}};
    ws.emplace_back(w);
  }
  // THEN the point inside the second one names walker 1, with its (negative) distance
  const auto inside = nearest_walker(ws, 0.0, math::Vec3(3.1, 0.0, 1.0));
  ASSERT_TRUE(inside.has_value());
  EXPECT_EQ(inside->walker, 1u);
  EXPECT_NEAR(inside->distance_m, -0.2, 1e-12);
  EXPECT_EQ(nearest_walker(ws, 0.0, math::Vec3(6.5, 0.0, 1.0))->walker, 2u);
  EXPECT_EQ(nearest_walker(ws, 0.0, math::Vec3(-1.0, 0.0, 1.0))->walker, 0u);
  // AND of two at the same distance, the first; walker_clearance is its distance
  EXPECT_EQ(nearest_walker(ws, 0.0, math::Vec3(4.5, 0.0, 1.0))->walker, 1u);
  EXPECT_DOUBLE_EQ(*walker_clearance(ws, 0.0, math::Vec3(3.1, 0.0, 1.0)), inside->distance_m);
  EXPECT_FALSE(nearest_walker({}, 0.0, math::Vec3::Zero()).has_value());
}

TEST(Params, WalkersAreReadAndCheckedNamingTheEntry) {
  const Scenario s = Scenario::parse(
      std::string(kMinimal) +
          "world: {walkers: [{speed: 0.8, waypoints: [[0, -3], [0, 3]], start: 2}]}\n",
      "w.yaml");
  ASSERT_EQ(s.world.walkers.size(), 1u);
  EXPECT_DOUBLE_EQ(s.world.walkers[0].speed_mps, 0.8);
  EXPECT_EQ(s.world.walkers[0].waypoints_m.size(), 2u);
  EXPECT_NE(expect_refused(std::string(kMinimal) + "world: {walkers: [{speed: 1}]}\n")
                .find("world.walkers[0].waypoints"),
            std::string::npos);
  EXPECT_NE(expect_refused(std::string(kMinimal) + "world: {walkers: [{waypoints: [[0, x]]}]}\n")
                .find("world.walkers[0].waypoints[0]"),
            std::string::npos);
  EXPECT_NE(
      expect_refused(std::string(kMinimal) + "world: {walkers: [{waypoints: [[0, 0]], pace: 2}]}\n")
          .find("pace"),
      std::string::npos);
}

std::string load_refusal(const std::string& path) {
  try {
    Scenario::load(path);
  } catch (const ParamError& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << path;
  return "";
}

TEST(Params, WhatIsNoScenarioFileIsRefusedWithTheReason) {
  // GIVEN a directory, a symlink loop and a device given as the scenario
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      ("uav-load-" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  std::filesystem::create_directories(dir);
  std::filesystem::remove(dir / "a");
  std::filesystem::remove(dir / "b");
  std::filesystem::create_symlink(dir / "b", dir / "a");
  std::filesystem::create_symlink(dir / "a", dir / "b");
  // THEN each is refused at once, naming the path and why
  EXPECT_NE(load_refusal(dir.string()).find("a directory, not a scenario file"), std::string::npos);
  const std::string loop = load_refusal((dir / "a").string());
  EXPECT_NE(loop.find("symbolic links"), std::string::npos) << loop;
  EXPECT_NE(load_refusal("/dev/zero").find("/dev/zero: not a regular file"), std::string::npos);
  // AND a map file that is a device, or missing, is refused naming world.map_file and why
  const std::string zero = expect_refused(std::string(kMinimal) + "world: {map_file: /dev/zero}\n");
  EXPECT_NE(zero.find("world.map_file = /dev/zero: not a regular file"), std::string::npos) << zero;
  const std::string missing =
      expect_refused(std::string(kMinimal) + "world: {map_file: no/such/map.bt}\n");
  EXPECT_NE(missing.find("No such file"), std::string::npos) << missing;
  std::filesystem::remove_all(dir);
}

TEST(Params, AWorldBeyondTheVoxelLimitIsRefusedBeforeItIsBuilt) {
  // GIVEN a box 800 m wide at 5 cm: 1.6e10 voxels, hundreds of GB while the map is built
  const std::string world =
      "world:\n  resolution: 0.05\n  obstacles:\n"
      "    - {type: box, center: [400, 0, 1.5], size: [800, 800, 3]}\n";
  // THEN it is refused at once, naming the count, the resolution and the limit's key
  const std::string e = expect_refused(std::string(kMinimal) + world);
  EXPECT_NE(e.find("world.max_voxels = 20000000"), std::string::npos) << e;
  EXPECT_NE(e.find("1.56"), std::string::npos) << e;
  EXPECT_NE(e.find("world.resolution = 0.05"), std::string::npos) << e;
  // AND at 2 m resolution it is 480000 voxels: accepted
  const std::string coarse =
      "world:\n  resolution: 2.0\n  obstacles:\n"
      "    - {type: box, center: [400, 0, 1.5], size: [800, 800, 3]}\n";
  EXPECT_NO_THROW(Scenario::parse(std::string(kMinimal) + coarse, "coarse.yaml"));
}

TEST(Params, MissingFileIsNamed) {
  try {
    Scenario::load("no/such/file.yaml");
    FAIL();
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/file.yaml"), std::string::npos);
  }
}

TEST(Params, ShippedScenariosLoad) {
  // Every file under deploy/scenarios must pass validation.
  int n = 0;
  for (const auto& f :
       std::filesystem::directory_iterator(std::string(UAV_SOURCE_DIR) + "/deploy/scenarios")) {
    if (f.path().extension() != ".yaml") continue;
    EXPECT_NO_THROW(Scenario::load(f.path().string())) << f.path();
    ++n;
  }
  EXPECT_GE(n, 2);
}

TEST(TopicTable, EveryTopicHasKnownProfilesAndEveryRoleADefault) {
  for (const auto& t : table::topics()) {
    EXPECT_FALSE(t.type.empty()) << t.name;
    for (std::string_view p : {t.lockstep, t.realtime, t.record}) {
      EXPECT_FALSE(p.empty()) << t.name;
    }
    EXPECT_EQ(&table::topic(t.name), &t);
  }
  EXPECT_THROW(table::topic("no/such"), std::out_of_range);
  for (const auto& r : table::roles()) EXPECT_FALSE(r.executable.empty()) << r.name;
  EXPECT_TRUE(table::is_observer("observer/cyclone"));
  EXPECT_FALSE(table::is_observer("target"));
}

// The registry of roles (uav/roles.hpp) is where the topic table and the sections come from.
TEST(Roles, EachRoleAnswersOnlyOnItsOwnAckTopicAndOwnsItsSection) {
  // GIVEN every registered role
  ASSERT_FALSE(roles::all().empty());
  int previous = std::numeric_limits<int>::min();
  for (const roles::Role& r : roles::all()) {
    // THEN they are in start order, the master (dynamics) last: the others must be listening
    EXPECT_LE(previous, r.start_order) << r.name;
    previous = r.start_order;
    // AND each writes, of the ack topics, only its own sim/ack/ROLE (the master has none)
    for (const table::TopicRow& t : r.topics) {
      if (t.type == table::kAckType) EXPECT_EQ(t.name, table::ack_topic(r.name)) << r.name;
      EXPECT_EQ(&table::topic(t.name), &table::topic(t.name));  // in the table
    }
    // AND its section is found by name, and a scenario's rate for the role is its rate key's
    for (const roles::Section& section : r.sections) {
      EXPECT_EQ(roles::section(section.name), &section);
    }
    EXPECT_EQ(roles::find(r.name), &r);
  }
  EXPECT_EQ(roles::all().back().name, "dynamics");
  EXPECT_EQ(roles::find("no_such_role"), nullptr);
  Scenario s = Scenario::parse(
      "run: {rate_hz: 100}\ncontroller: {rate_hz: 50}\n"
      "services: {controller: uav_controller, dynamics: uav_dynamics}\n",
      "rates.yaml");
  EXPECT_EQ(s.rate_hz("controller"), 50.0);
  EXPECT_EQ(s.rate_hz("avoidance"), 100.0);
  // AND an unknown section's error lists every registered section
  try {
    Scenario::parse("controler: {}\n", "typo.yaml");
    ADD_FAILURE() << "an unknown section was accepted";
  } catch (const ParamError& e) {
    for (const roles::Role& r : roles::all()) {
      for (const roles::Section& section : r.sections) {
        EXPECT_NE(std::string(e.what()).find(std::string(section.name)), std::string::npos)
            << e.what();
      }
    }
  }
}

// A program that fails says why, whichever thread failed (uav/fatal.hpp).
TEST(Fatal, AnExceptionLeavingAThreadIsReportedWithItsMessageAndStatusOne) {
  // GIVEN a worker thread that throws (as a recorder's writing thread on a full disk could)
  // THEN the process prints the program, "error" and the message, and exits 1 (not an abort).
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        fatal::report_terminate("uav_test");
        std::thread worker([] { throw std::runtime_error("run/x.csv: No space left on device"); });
        worker.join();
      },
      ::testing::ExitedWithCode(1),
      "uav_test: error: uncaught exception: run/x.csv: No space left on device");
}

TEST(Fatal, GuardedMainReportsWhatLeavesMainAndReturnsOne) {
  testing::internal::CaptureStderr();
  const int code = fatal::guarded_main("uav_test", []() -> int { throw 42; });
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(code, 1);
  EXPECT_EQ(err, "uav_test: error: an exception that is not a std::exception\n");
  testing::internal::CaptureStderr();
  EXPECT_EQ(fatal::guarded_main("uav_test",
                                []() -> int { throw std::runtime_error("map.bt: truncated"); }),
            1);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "uav_test: error: map.bt: truncated\n");
  EXPECT_EQ(fatal::guarded_main("uav_test", [] { return 3; }), 3);
}

}  // namespace
}  // namespace uav
