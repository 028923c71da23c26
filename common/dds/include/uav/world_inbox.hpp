// The static world of a run as a service receives it: the world role publishes the obstacle map
// once, latched, on world/octomap before readiness (services/world). A service that needs it
// declares an every-sample input whose callback is put(), and waits in on_open() until has():
//
//   service::Input<msg::OctomapMsg>& map_in_ = input<msg::OctomapMsg>(
//       [this](const msg::OctomapMsg& m) { world_.put(m); }, "latched: the static world");
//   void on_open() override {
//     if (!wait_latched([this] { return world_.has(); }, "world/octomap", "world")) return;
//     map_ = world_.take(); }
//
// Header-only: the services that read the map link uav_map (uav/world.hpp), uav_dds does not.
#pragma once

#include <octomap/OcTree.h>
#include <uav_msgs/uav_msgs.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <vector>

#include "uav/world.hpp"

namespace uav {

class WorldInbox {
 public:
  // From the reader's listener: keeps the first map (the world publishes one).
  void put(const msg::OctomapMsg& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!bytes_ && !taken_) bytes_ = m.data();
  }
  bool has() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return bytes_.has_value();
  }
  // The map, parsed (world::from_bytes throws on a malformed stream); once.
  std::unique_ptr<octomap::OcTree> take() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!bytes_) throw std::logic_error("world/octomap: no map received");
    std::unique_ptr<octomap::OcTree> map = world::from_bytes(*bytes_);
    bytes_.reset();
    taken_ = true;
    return map;
  }

 private:
  mutable std::mutex mutex_;
  std::optional<std::vector<std::uint8_t>> bytes_;
  bool taken_ = false;
};

}  // namespace uav
