// DDS Security for a participant: PKI-DH authentication, Access-Permissions access control and
// AES-GCM-GMAC encryption, with the files deploy/security/make-keys.sh creates.
#pragma once

#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <string>

namespace uav::security {

// Sets the security properties of `qos` for `service` from the directory `dir` (as written by
// deploy/security/make-keys.sh). Throws std::runtime_error naming a missing file.
void apply(eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& service,
           const std::string& dir);

}  // namespace uav::security
