// The recorder role, declared once (uav/roles.hpp): what the registry, the topic table, the
// scenario and the tools know of it.
#include "uav/roles.hpp"
#include "uav/scenario.hpp"

namespace uav::recorder {
roles::Role role() {
  roles::Role r;
  r.name = "recorder";
  r.executables = {"uav_recorder"};
  r.start_order = 10;
  r.meaning = "records every topic, computes metrics.json";
  r.topics = {
      roles::ack_row("sim/ack/recorder", "the recorder's readiness answer (tick -1)"),
  };
  return r;
}

}  // namespace uav::recorder
