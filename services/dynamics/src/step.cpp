#include "dynamics/step.hpp"

#include <algorithm>
#include <cstddef>
#include <utility>

#include "uav/params.hpp"

namespace uav::dynamics {
namespace {

// "0.8 m/s, clearance -0.01 m at (x, y, z)": a contact's speed, depth and place, for people.
std::string contact_text(const ContactEvent& e) {
  return format_number(e.speed_mps) + " m/s, clearance " + format_number(e.clearance_m) +
         " m at (" + format_number(e.position_m.x()) + ", " + format_number(e.position_m.y()) +
         ", " + format_number(e.position_m.z()) + ")";
}

// A contact of vehicle `id` at state v; its text is what (and which) it hit, then contact_text.
ContactEvent contact(std::int64_t k, std::uint32_t id, const VehicleSample& v, std::string kind,
                     std::string hit, std::int64_t hit_index, double speed_mps,
                     double clearance_m) {
  ContactEvent e;
  e.tick = k;
  e.time_s = v.time_s;
  e.vehicle_id = id;
  e.kind = std::move(kind);
  e.hit = std::move(hit);
  e.hit_index = hit_index;
  e.speed_mps = speed_mps;
  e.clearance_m = clearance_m;
  e.position_m = v.position_m;
  e.text = e.hit + (hit_index >= 0 ? " " + std::to_string(hit_index) : std::string()) + " at ";
  return e;
}

}  // namespace

Step::Step(const Scenario& s) : s_(s) {
  if (s_.wind.enabled()) wind_.emplace(s_.wind, s_.run.dt());
  vehicles_.reserve(s_.vehicle_count());
  for (std::size_t i = 0; i < s_.vehicle_count(); ++i) {
    Vehicle& v = vehicles_.emplace_back(s_.vehicle_of(i), s_.vehicle_spec(i).id);
    v.on_ground = v.body.lowest_point_m() <= 0.0;  // started on its feet: no touchdown
  }
}

// Obstacle contacts from the same map and radius as the recorder's clearance.
void Step::set_map(const octomap::OcTree& map) { clearance_.emplace(map); }

StepOutputs Step::publish(std::int64_t k) {
  StepOutputs out;
  const double time_s = static_cast<double>(k) * s_.run.dt();
  out.states.reserve(vehicles_.size());
  for (const Vehicle& vehicle : vehicles_) {
    VehicleSample v = vehicle.body.state();
    v.tick = k;
    v.time_s = time_s;
    v.command_tick = v.motors_cut ? -1 : vehicle.command_tick;
    out.states.push_back(v);
  }
  if (wind_) {
    // The wind of the step from k to k + 1, held over it as the thrusts are; one wind for all.
    const math::Vec3 w = wind_->velocity();
    for (Vehicle& vehicle : vehicles_) vehicle.body.set_wind(w);
    out.wind = WindSample{k, time_s, w, wind_->mean()};
  }
  return out;
}

void Step::command(std::size_t vehicle, const MotorThrusts& thrust_n, std::int64_t tick) {
  vehicles_[vehicle].body.set_motor_thrusts(thrust_n);
  vehicles_[vehicle].command_tick = tick;
}

void Step::integrate(
    const std::function<void(std::size_t, const std::function<void(std::size_t)>&)>& for_each) {
  const double dt = s_.run.dt();
  // A wreck at rest on the ground stays as it is: no step (the ground contact's substeps would
  // cost a crashed run most of its speed for the rest of it).
  for_each(vehicles_.size(), [&](std::size_t i) {
    if (!vehicles_[i].at_rest) vehicles_[i].body.step(dt);
  });
  if (wind_) wind_->step();
}

// A contact ends once the vehicle is clear by kReleaseM: resting does not make a new touchdown of
// each millimetre of settling. The speed told is the vehicle's at the tick before the contact (the
// contact force then brakes it).
std::vector<ContactEvent> Step::contacts(std::int64_t k, const std::vector<VehicleSample>& states,
                                         const std::vector<WalkerSample>& walkers) {
  constexpr double kReleaseM = 0.005;
  constexpr double kRestMps = 1e-3, kRestRadps = 1e-3;  // a wreck this still is at rest
  std::vector<ContactEvent> events;
  for (std::size_t i = 0; i < vehicles_.size(); ++i) {
    Vehicle& vehicle = vehicles_[i];
    const VehicleSample& v = states[i];
    const std::size_t told = events.size();  // the events before this vehicle's
    const double lowest = vehicle.body.lowest_point_m();
    if (lowest < 0.0 && !vehicle.on_ground) {
      const bool crash = vehicle.speed_before > s_.vehicle.crash_speed_mps;
      ContactEvent e = contact(k, vehicle.id, v, crash ? "crash" : "touchdown", "ground", -1,
                               vehicle.speed_before, lowest);
      e.text += format_number(vehicle.speed_before) + " m/s";
      events.push_back(std::move(e));
      vehicle.on_ground = true;
    } else if (lowest > kReleaseM) {
      vehicle.on_ground = false;
    }
    if (clearance_) {
      const double c = clearance_->clearance(v.position_m, s_.vehicle.radius_m);
      if (vehicle.wrecked) hold_on_obstacle(vehicle, c);
      if (c < 0.0 && !vehicle.on_obstacle) {
        ContactEvent e =
            contact(k, vehicle.id, v, "crash", "obstacle", -1, v.velocity_mps.norm(), c);
        e.text += contact_text(e);
        events.push_back(std::move(e));
      }
      vehicle.on_obstacle = c < 0.0;
    }
    if (!walkers.empty()) {
      // A walker is an obstacle that moves: the vehicle's sphere against its cylinder; the
      // nearest one is the one it touches.
      const NearestWalker n = *nearest_walker(walkers, v.position_m);
      const double c = n.distance_m - s_.vehicle.radius_m;
      if (c < 0.0 && !vehicle.on_walker) {
        ContactEvent e = contact(k, vehicle.id, v, "crash", "walker",
                                 static_cast<std::int64_t>(n.walker), v.velocity_mps.norm(), c);
        e.text += contact_text(e);
        events.push_back(std::move(e));
      }
      vehicle.on_walker = c < 0.0;
    }
    // Another vehicle is an obstacle too: two spheres of vehicle.radius_m. Each of the two tells
    // the crash, naming the other.
    for (std::size_t j = 0; j < vehicles_.size(); ++j) {
      if (j == i) continue;
      const double c = (v.position_m - states[j].position_m).norm() - 2.0 * s_.vehicle.radius_m;
      const bool touching = c < 0.0;
      if (touching && !vehicle.touching.count(j)) {
        ContactEvent e = contact(k, vehicle.id, v, "crash", "vehicle", vehicles_[j].id,
                                 v.velocity_mps.norm(), c);
        e.text += contact_text(e);
        events.push_back(std::move(e));
      }
      if (touching) {
        vehicle.touching.insert(j);
      } else {
        vehicle.touching.erase(j);
      }
    }
    vehicle.speed_before = v.velocity_mps.norm();
    if (vehicle.wrecked && vehicle.on_ground && vehicle.speed_before < kRestMps &&
        v.body_rates_radps.norm() < kRestRadps) {
      vehicle.at_rest = true;
    }
    if (vehicle.wrecked) {
      // Its fall from the crash, and what it touches on the way, are that crash's.
      events.erase(
          std::remove_if(events.begin() + static_cast<std::ptrdiff_t>(told), events.end(),
                         [&](const ContactEvent& e) { return e.vehicle_id == vehicle.id; }),
          events.end());
    } else if (s_.vehicle.crash_ends_flight) {
      const auto crash =
          std::find_if(events.begin() + static_cast<std::ptrdiff_t>(told), events.end(),
                       [](const ContactEvent& e) { return e.kind == "crash"; });
      if (crash != events.end()) {
        crash->text += "; the flight ends (motors cut)";
        end_flight(vehicle);
      }
    }
  }
  return events;
}

// The crash's end of a flight: the motors cut for good, and the body falls from the place of the
// contact, its horizontal motion and its rotation stopped there and its attitude levelled (what
// it hit holds it; the ground then takes the fall, as it takes any).
void Step::end_flight(Vehicle& vehicle) {
  vehicle.wrecked = true;
  vehicle.body.cut_motors();
  VehicleSample s = vehicle.body.state();
  s.velocity_mps = math::Vec3(0.0, 0.0, std::min(0.0, s.velocity_mps.z()));
  s.body_rates_radps = math::Vec3::Zero();
  // Level, keeping its heading: it drops onto its feet, not tumbling on the ground into what it
  // hit (the ground's contact knows nothing of the map).
  s.euler_rad = math::Vec3(0.0, 0.0, s.euler_rad.z());
  vehicle.body.set_state(s);
  vehicle.rest = s;
  vehicle.crash_clearance_m = 0.0;
  if (clearance_) {
    vehicle.crash_clearance_m =
        std::min(0.0, clearance_->clearance(s.position_m, s_.vehicle.radius_m));
  }
}

// A wreck falling onto an obstacle below (a box's top, the wider part of what it hit) rests on
// it: a fall that would take it deeper into the map than the crash did is undone, and it stays,
// still, where it last was no deeper. The ground takes the other falls (Simbody's contact).
void Step::hold_on_obstacle(Vehicle& vehicle, double clearance_m) {
  constexpr double kSlackM = 0.002;
  if (clearance_m < vehicle.crash_clearance_m - kSlackM) {
    VehicleSample still = vehicle.rest;
    still.velocity_mps = math::Vec3::Zero();
    still.body_rates_radps = math::Vec3::Zero();
    vehicle.body.set_state(still);
  } else {
    vehicle.rest = vehicle.body.state();
  }
}

}  // namespace uav::dynamics
