#include "uav/security.hpp"

#include <stdexcept>

namespace uav::security {

void apply(eprosima::fastdds::dds::DomainParticipantQos&, const std::string& service,
           const std::string& dir) {
  throw std::runtime_error(service + ": DDS Security requested (" + dir +
                           ") but not built into this version");
}

}  // namespace uav::security
