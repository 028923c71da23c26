// Where a binary finds its data: relative to its own executable, as in an install
// (PREFIX/bin/uav_x and PREFIX/share/uav-follow/...) and in the build tree, which has the same
// layout (build/bin, build/share/uav-follow). No source path is compiled in.
#pragma once

#include <string>

namespace uav::paths {

// PREFIX/share/uav-follow for the running executable at PREFIX/bin/NAME.
std::string data_dir();
// data_dir() + "/" + relative; throws std::runtime_error naming the path if it does not exist.
std::string data_file(const std::string& relative);
// The basename of the running executable (for messages and sim/hello).
std::string program_name();

}  // namespace uav::paths
