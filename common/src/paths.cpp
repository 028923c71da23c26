#include "uav/paths.hpp"

#include <filesystem>
#include <stdexcept>

namespace uav::paths {
namespace {

std::filesystem::path executable() {
  std::error_code error;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) throw std::runtime_error("cannot find the running executable (/proc/self/exe)");
  return exe;
}

}  // namespace

std::string data_dir() {
  return (executable().parent_path().parent_path() / "share" / "uav-follow").string();
}

std::string data_file(const std::string& relative) {
  const std::string path = data_dir() + "/" + relative;
  if (!std::filesystem::exists(path)) {
    throw std::runtime_error(path + ": missing (the data of uav-follow belongs in " + data_dir() +
                             ", next to the bin directory of this executable)");
  }
  return path;
}

std::string program_name() { return executable().filename().string(); }

}  // namespace uav::paths
