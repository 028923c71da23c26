#include "target_service.hpp"

namespace uav::target {
namespace {
constexpr std::size_t kMaxPathPoints = 8192;  // the IDL bound of TargetPath
}

void TargetService::publish_path(std::size_t person, const std::vector<math::Vec2>& path,
                                 const std::string& planner) {
  msg::TargetPath m;
  m.tick(-1);
  m.planner(planner);
  m.seed(scenario().person(person).seed);
  const std::size_t stride = path.size() / kMaxPathPoints + 1;
  for (std::size_t i = 0; i < path.size(); i += stride) {
    m.x_m().push_back(path[i].x());
    m.y_m().push_back(path[i].y());
  }
  if (!path.empty() && (path.size() - 1) % stride != 0 && m.x_m().size() < kMaxPathPoints) {
    m.x_m().push_back(path.back().x());
    m.y_m().push_back(path.back().y());
  }
  for (std::size_t i = 0; i < scenario().vehicle_count(); ++i) {
    const VehicleSpec v = scenario().vehicle_spec(i);
    if (v.person != person) continue;
    m.vehicle_id(v.id);
    path_.write(m);
  }
}

void TargetService::step(const service::TickInfo& t) {
  const StepOutputs out = steps_[t.vehicle].step(StepInputs{}, t);
  msg::TargetState m = to_msg(out.state, vehicle_id());
  state_.write(m);  // its answer, last
}

}  // namespace uav::target
