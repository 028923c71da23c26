// The sensors role, declared once (uav/roles.hpp): what the registry, the topic table, the
// scenario and the tools know of it.
#include "uav/roles.hpp"
#include "uav/scenario.hpp"

namespace uav::sensors {
namespace {

Schema schema(SensorsConfig& c) {
  Schema s("sensors");
  s.number("rate_hz", &c.rate_hz, 0.0, 1000.0, "Hz",
           "its tick rate: 0 is run.rate_hz; else run.rate_hz must be a multiple of it");
  s.number("range", &c.range_m, 0.05, 50.0, "m", "d0: beam range")
      .number("self_radius", &c.self_radius_m, 0.0, 5.0, "m",
              "voxels closer than this to the centre are the vehicle itself (self-filter)")
      .number("noise_range_sigma", &c.noise_range_sigma_m, 0.0, 5.0, "m", "range noise sigma")
      .number("noise_dropout", &c.noise_dropout, 0.0, 1.0, "",
              "probability a beam drops out (tof: at the full range, less nearer)")
      .flag("tof", &c.tof,
            "time-of-flight model: signal fail grows with range^2, sigma fail beyond 3 sigma")
      .number("beam_fov_rad", &c.beam_fov_rad, 0.0, 0.78, "rad",
              "a beam's horizontal field of view (0: a single ray; VL53L1X: 0.47)")
      .integer("beam_rays", &c.beam_rays, 2, 33, "rays across a beam's field of view")
      .integer("noise_seed", &c.noise_seed, 0, 4294967295.0, "seed of the sensor noise")
      .flag("imu", &c.imu, "an IMU on sensors/imu, every sensors tick")
      .number("imu_gyro_noise_density", &c.imu_gyro_noise_density, 0.0, 1.0, "rad/s/sqrt(Hz)",
              "gyro white noise")
      .number("imu_gyro_random_walk", &c.imu_gyro_random_walk, 0.0, 1.0, "rad/s^2/sqrt(Hz)",
              "gyro bias random walk")
      .number("imu_gyro_bias_sigma", &c.imu_gyro_bias_sigma, 0.0, 1.0, "rad/s",
              "gyro turn-on bias, per axis")
      .number("imu_accel_noise_density", &c.imu_accel_noise_density, 0.0, 10.0, "m/s^2/sqrt(Hz)",
              "accelerometer white noise")
      .number("imu_accel_random_walk", &c.imu_accel_random_walk, 0.0, 10.0, "m/s^3/sqrt(Hz)",
              "accelerometer bias random walk")
      .number("imu_accel_bias_sigma", &c.imu_accel_bias_sigma, 0.0, 10.0, "m/s^2",
              "accelerometer turn-on bias, per axis")
      .number("position_rate_hz", &c.position_rate_hz, 0.0, 1000.0, "Hz",
              "position fix on sensors/position (0: none); the sensors' rate must be a multiple")
      .vector("position_sigma_m", &c.position_sigma_m, 0.0, 100.0, "m",
              "position fix noise per world axis")
      .number("position_latency_s", &c.position_latency_s, 0.0, 2.0, "s",
              "a fix is measured this long before the tick that delivers it")
      .number("altimeter_rate_hz", &c.altimeter_rate_hz, 0.0, 1000.0, "Hz",
              "altimeter on sensors/altimeter (0: none); the sensors' rate must be a multiple")
      .number("altimeter_sigma_m", &c.altimeter_sigma_m, 0.0, 100.0, "m", "altimeter noise");
  return s;
}

}  // namespace

roles::Role role() {
  roles::Role r;
  r.name = "sensors";
  r.executables = {"uav_sensors"};
  r.answers_ticks = true;
  r.control_path = true;
  r.start_order = 20;
  r.meaning = "the eight proximity beams over the world's map and walkers";
  r.topics = {
      roles::ack_row("sim/ack/sensors",
                     "the sensors' lockstep answers: tick -1 is ready, tick k is done"),
      {"sensors/proximity", "uav::msg::Proximity", "control", "watched", "record", false,
       "the eight beams cast from the state of the tick"},
      {"sensors/imu", "uav::msg::ImuSample", "control", "control", "record", false,
       "IMU: mean specific force and body rate over the sensors step, with noise and bias"},
      {"sensors/position", "uav::msg::PositionFix", "control", "control", "record", false,
       "position fix at its own rate, with noise, carrying the time it was measured"},
      {"sensors/altimeter", "uav::msg::AltimeterSample", "control", "control", "record", false,
       "height above the ground at its own rate, with noise"},
  };
  r.sections = {roles::typed_section("sensors", &Scenario::sensors, schema)};
  return r;
}

}  // namespace uav::sensors
