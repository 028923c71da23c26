// uav_target_planner: the target role of scenarios 2-4. The person walks a path that OMPL's
// RRT-Connect plans through the map (report sections 3.5-3.7).
#include <iostream>
#include <mutex>
#include <optional>

#include "target/planner.hpp"
#include "target_service.hpp"
#include "uav/world.hpp"

namespace uav::target {
namespace {

const char* kAbout =
    "uav_target_planner: the walking person of scenarios 2-4, on a path planned by OMPL's\n"
    "RRT-Connect (seed target.seed) through the map, corners rounded by quadratic Bezier.\n"
    "No map within target.map_timeout or no path within target.plan_time: exit status 1.\n";

class PlannerService final : public TargetService {
 public:
  using TargetService::TargetService;

 private:
  void on_open() override {
    const Scenario& s = scenario();
    std::unique_ptr<octomap::OcTree> map;
    if (!s.services.has("world")) {
      // No world in this run (e.g. scenario 1 with the planner swapped in): plan in free space.
      map = std::make_unique<octomap::OcTree>(s.world.resolution_m);
    } else {
      const auto have_map = [this] {
        std::lock_guard<std::mutex> lock(map_mutex_);
        return map_bytes_.has_value();
      };
      if (!wait(have_map, s.target.map_timeout_s)) {
        if (stopping()) return;
        throw std::runtime_error("no world/octomap within target.map_timeout = " +
                                 std::to_string(s.target.map_timeout_s) + " s (is " + who("world") +
                                 " running?)");
      }
      std::lock_guard<std::mutex> lock(map_mutex_);
      map = world::from_bytes(*map_bytes_);
      map_bytes_.reset();
    }
    // A path per person: planned in the static world (the walkers and vehicles move).
    std::vector<PathWalker> walkers;
    for (std::size_t p = 0; p < s.people_count(); ++p) {
      const TargetConfig& person = s.person(p);
      const PlannedPath path = plan_path(*map, person);
      std::cerr << "uav_target_planner: RRT-Connect (seed " << person.seed << ") found "
                << path.waypoints.size() << " waypoints, " << path.length_m << " m"
                << (s.people_count() > 1 ? " for person " + std::to_string(p + 1) : "") << "\n";
      walkers.emplace_back(path.smoothed, person.speed_mps, person.start_delay_s);
      publish_path(p, path.smoothed, "rrt_connect");
    }
    std::lock_guard<std::mutex> lock(map_mutex_);
    walkers_ = std::move(walkers);
  }
  TargetSample at(std::size_t person, double time_s) const override {
    return walkers_->at(person).at(time_s);
  }

  std::mutex map_mutex_;
  std::optional<std::vector<std::uint8_t>> map_bytes_;
  service::Input<msg::OctomapMsg>& map_ = input<msg::OctomapMsg>(
      [this](const msg::OctomapMsg& m) {
        std::lock_guard<std::mutex> lock(map_mutex_);
        if (!walkers_) map_bytes_ = m.data();
      },
      "latched: the map to plan in, waited for up to target.map_timeout");
  std::optional<std::vector<PathWalker>> walkers_;  // per person, once planned
};

}  // namespace
}  // namespace uav::target

namespace uav::target {
service::Factory planner_factory() {
  return service::factory_of<PlannerService>("uav_target_planner", kAbout);
}
}  // namespace uav::target
