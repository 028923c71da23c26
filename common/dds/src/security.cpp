#include "uav/security.hpp"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <utility>
#include <vector>

namespace uav::security {
namespace {

namespace fs = std::filesystem;

// Fast DDS reads every document through a URI; "file://" + an absolute path works whatever the
// working directory of the service.
std::string file_uri(const fs::path& p) { return "file://" + p.string(); }

}  // namespace

void apply(eprosima::fastdds::dds::DomainParticipantQos& qos, const std::string& service,
           const std::string& dir) {
  if (service.empty() || service.find('/') != std::string::npos || service == "." ||
      service == "..") {
    throw std::runtime_error("DDS Security: '" + service + "' is not an identity name");
  }
  std::error_code ec;
  const fs::path root = fs::absolute(dir, ec);
  if (ec) throw std::runtime_error("DDS Security: bad directory '" + dir + "': " + ec.message());
  const fs::path identity = root / service;
  // The shared documents first, then the service's own: the first missing one is named.
  const std::vector<std::pair<std::string, fs::path>> files = {
      {"dds.sec.auth.builtin.PKI-DH.identity_ca", root / "ca" / "identity_ca.pem"},
      {"dds.sec.auth.builtin.PKI-DH.identity_certificate", identity / "cert.pem"},
      {"dds.sec.auth.builtin.PKI-DH.private_key", identity / "key.pem"},
      {"dds.sec.access.builtin.Access-Permissions.permissions_ca",
       root / "ca" / "permissions_ca.pem"},
      {"dds.sec.access.builtin.Access-Permissions.governance", root / "governance.p7s"},
      {"dds.sec.access.builtin.Access-Permissions.permissions", identity / "permissions.p7s"},
  };
  // Fast DDS only says that the participant could not be created; a missing file is the common
  // mistake (wrong directory, a role without an identity), so name it here.
  for (const auto& [property, path] : files) {
    if (!fs::is_regular_file(path, ec) || !std::ifstream(path)) {
      throw std::runtime_error(service + ": DDS Security: cannot read " + path.string() +
                               " (UAV_SECURITY_DIR=" + dir +
                               "; deploy/security/make-keys.sh DIR creates the files)");
    }
  }
  auto& props = qos.properties().properties();
  props.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
  props.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
  props.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  for (const auto& [property, path] : files) props.emplace_back(property, file_uri(path));
}

}  // namespace uav::security
