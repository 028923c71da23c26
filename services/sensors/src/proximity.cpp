#include "sensors/proximity.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "uav/world.hpp"

namespace uav::sensors {

namespace {

using math::Vec3;

}  // namespace

ProximitySensors::ProximitySensors(const octomap::OcTree& map, const SensorsConfig& config)
    : map_(map), config_(config), generator_(config.noise_seed) {
  if (!(config.range_m > 0.0)) throw std::invalid_argument("sensors: range_m must be positive");
  if (!(config.self_radius_m >= 0.0)) {
    throw std::invalid_argument("sensors: self_radius_m must not be negative");
  }
  if (!(config.noise_range_sigma_m >= 0.0) || !(config.noise_dropout >= 0.0) ||
      !(config.noise_dropout <= 1.0)) {
    throw std::invalid_argument("sensors: noise sigma must be >= 0 and dropout in [0, 1]");
  }
}

BeamReading ProximitySensors::cast_beam(const Vec3& origin, const Vec3& direction) const {
  BeamReading r;
  r.status = BeamStatus::kOutOfRange;
  r.origin_m = origin;
  r.direction = direction;
  r.range_m = config_.range_m;
  const double start = config_.self_radius_m;
  if (start < config_.range_m) {
    if (const auto range = world::first_occupied(map_, origin, direction, start, config_.range_m)) {
      r.hit = true;
      r.status = BeamStatus::kValid;
      r.range_m = *range;
    }
  }
  r.hit_point_m = origin + r.range_m * direction;
  return r;
}

double ProximitySensors::uniform() {
  // 32 random bits mapped to the open interval (0, 1); mt19937's output sequence is fixed by the
  // standard, this mapping by us.
  return (static_cast<double>(generator_() & 0xffffffffu) + 0.5) / 4294967296.0;
}

double ProximitySensors::standard_normal() {
  // Box-Muller; u1 > 0, so the logarithm is finite.
  const double u1 = uniform();
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * math::kPi * u2);
}

std::array<BeamReading, kBeamCount> ProximitySensors::cast(
    const VehicleSample& vehicle, const std::vector<MovingSphere>& others,
    const std::vector<WalkerSample>& walkers) {
  if (!vehicle.position_m.allFinite() || !vehicle.euler_rad.allFinite()) {
    // A diverged state upstream: refuse loudly rather than publish beams from nowhere.
    throw std::invalid_argument("sensors: the vehicle pose of tick " +
                                std::to_string(vehicle.tick) + " is not finite");
  }
  const math::Mat3 body_to_world = math::rotation_from_euler(vehicle.euler_rad);
  const bool dropout = config_.noise_dropout > 0.0;
  const bool range_noise = config_.noise_range_sigma_m > 0.0;
  std::array<BeamReading, kBeamCount> readings;
  for (std::size_t b = 0; b < kBeamCount; ++b) {
    BeamReading& r = readings[b];
    const Vec3 axis_b = beam_direction_body(b);
    r = cast_beam(vehicle.position_m, (body_to_world * axis_b).normalized());
    // A field of view: rays across it in the body's horizontal plane; the nearest one's range,
    // along the axis (a ranger reports a distance, not where in its cone it came from).
    const int rays = config_.beam_fov_rad > 0.0 ? static_cast<int>(config_.beam_rays) : 1;
    for (int i = 0; i < rays; ++i) {
      Vec3 dir = r.direction;
      if (rays > 1) {
        const double off = config_.beam_fov_rad * (static_cast<double>(i) / (rays - 1) - 0.5);
        dir = (body_to_world * (Eigen::AngleAxisd(off, Vec3::UnitZ()) * axis_b)).normalized();
        const BeamReading side = cast_beam(vehicle.position_m, dir);
        if (side.hit && (!r.hit || side.range_m < r.range_m)) {
          r.hit = true;
          r.status = BeamStatus::kValid;
          r.range_m = side.range_m;
          r.hit_velocity_mps.setZero();  // a wall nearer than a walker another ray met
        }
      }
      if (!walkers.empty()) {
        const auto w =
            cast_walkers(walkers, r.origin_m, dir, config_.self_radius_m, config_.range_m);
        if (w && (!r.hit || w->range_m < r.range_m)) {
          r.hit = true;
          r.status = BeamStatus::kValid;
          r.range_m = w->range_m;
          r.hit_velocity_mps = w->state.velocity_mps;
        }
      }
      if (!others.empty()) {
        const auto o =
            cast_spheres(others, r.origin_m, dir, config_.self_radius_m, config_.range_m);
        if (o && (!r.hit || o->range_m < r.range_m)) {
          r.hit = true;
          r.status = BeamStatus::kValid;
          r.range_m = o->range_m;
          r.hit_velocity_mps = others[o->sphere].velocity_mps;
        }
      }
    }
    r.hit_point_m = r.origin_m + r.range_m * r.direction;
    // Draw every number a beam may need before looking at the reading, so the sequence of draws
    // does not depend on what was hit (nor on the model: tof uses the same two draws).
    const double u = dropout ? uniform() : 1.0;
    const double z = range_noise ? standard_normal() : 0.0;
    if (!r.hit) continue;  // kOutOfRange from cast_beam
    bool dropped, sigma_fail = false;
    if (config_.tof) {
      // A weaker return from farther away: the signal fails with probability p (r / d0)^2.
      const double share = r.range_m / config_.range_m;
      dropped = u < config_.noise_dropout * share * share;
      sigma_fail = std::abs(z) > 3.0;
    } else {
      dropped = u < config_.noise_dropout;
    }
    if (dropped || sigma_fail) {
      r.hit = false;
      r.status = dropped ? BeamStatus::kSignalFail : BeamStatus::kSigmaFail;
      r.range_m = config_.range_m;
      r.hit_velocity_mps.setZero();
    } else {
      r.range_m = std::clamp(r.range_m + config_.noise_range_sigma_m * z, 0.0, config_.range_m);
    }
    r.hit_point_m = r.origin_m + r.range_m * r.direction;
  }
  return readings;
}

}  // namespace uav::sensors
