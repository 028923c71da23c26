// The world role, declared once (uav/roles.hpp): what the registry, the topic table, the scenario
// and the tools know of it. The scenario's loader adds it (services.world: uav_world) to a world
// with obstacles, a map file or walkers unless the scenario names another executable; its settings
// are the scenario's world section, which the dynamics, sensors, detector and recorder read too.
#include "uav/roles.hpp"

namespace uav::world {

roles::Role role() {
  roles::Role r;
  r.name = "world";
  r.executables = {"uav_world", "uav_world_shadow"};
  r.answers_ticks = true;
  // On the sensing path: the sensors, the detector and the dynamics wait for world/walkers of
  // tick k before they answer it, so a starved world holds up the control path.
  r.control_path = true;
  r.start_order = 15;
  r.meaning =
      "the world: the obstacle map (world/octomap) and the walkers of each tick (world/walkers)";
  r.topics = {
      roles::ack_row("sim/ack/world",
                     "the world's readiness answer (its ticks are answered by world/walkers)"),
      {"world/octomap", "uav::msg::OctomapMsg", "latched", "latched", "record_latched", true,
       "the static world: the obstacle map (OctoMap binary), once before readiness"},
      {"world/walkers", "uav::msg::WalkerStates", "control", "control", "record", false,
       "the moving obstacles at the tick (empty without walkers): the world's answer"},
  };
  return r;
}

}  // namespace uav::world
