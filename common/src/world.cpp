#include "uav/world.hpp"

#include <octomap/AbstractOcTree.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace uav::world {

namespace {

using math::Vec3;

// First lines of OctoMap's two file formats (written by writeBinary and by write).
const std::string kBinaryHeader = "# Octomap OcTree binary file";
const std::string kFullHeader = "# Octomap OcTree file";

// An OcTree addresses 2^16 voxels per axis, centred on the origin (key 32768 is the voxel
// [0, resolution)).
constexpr long kKeyOffset = 32768;
constexpr long kKeyCount = 65536;
constexpr unsigned kTreeDepth = 16;

// A centre exactly on the surface counts as inside; the slack absorbs the rounding of
// (i + 0.5) * resolution so that such ties do not depend on the last bit.
constexpr double kSurfaceSlack = 1e-9;

std::string format_xyz(const Vec3& v) {
  std::ostringstream s;
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

// Marks every voxel of the map whose centre lies in [lo, hi] and satisfies inside(centre).
template <class Inside>
std::size_t fill(const Vec3& lo, const Vec3& hi, const Inside& inside, octomap::OcTree& map) {
  const double res = map.getResolution();
  long first[3], last[3];
  for (int a = 0; a < 3; ++a) {
    // Voxel i spans [i res, (i + 1) res) and has its centre at (i + 0.5) res.
    first[a] = static_cast<long>(std::ceil(lo[a] / res - 0.5 - kSurfaceSlack));
    last[a] = static_cast<long>(std::floor(hi[a] / res - 0.5 + kSurfaceSlack));
    if (first[a] + kKeyOffset < 0 || last[a] + kKeyOffset >= kKeyCount) {
      throw std::runtime_error("extends from " + format_xyz(lo) + " to " + format_xyz(hi) +
                               " m, outside what an OcTree at " + std::to_string(res) +
                               " m can address (+-" + std::to_string(kKeyOffset * res) + " m)");
    }
  }
  const float occupied = map.getClampingThresMaxLog();
  std::size_t marked = 0;
  for (long i = first[0]; i <= last[0]; ++i) {
    for (long j = first[1]; j <= last[1]; ++j) {
      for (long k = first[2]; k <= last[2]; ++k) {
        const Vec3 centre((i + 0.5) * res, (j + 0.5) * res, (k + 0.5) * res);
        if (!inside(centre)) continue;
        const octomap::OcTreeKey key(static_cast<octomap::key_type>(i + kKeyOffset),
                                     static_cast<octomap::key_type>(j + kKeyOffset),
                                     static_cast<octomap::key_type>(k + kKeyOffset));
        // Lazy: inner nodes are brought up to date once, after the last primitive.
        map.setNodeValue(key, occupied, /*lazy_eval=*/true);
        ++marked;
      }
    }
  }
  return marked;
}

// An upright box turned by yaw about its vertical axis through centre.
std::size_t fill_box(const Vec3& centre, const Vec3& size, double yaw, octomap::OcTree& map) {
  const Vec3 half = 0.5 * size;
  const double c = std::cos(yaw), s = std::sin(yaw);
  const Vec3 reach(std::abs(c) * half.x() + std::abs(s) * half.y(),
                   std::abs(s) * half.x() + std::abs(c) * half.y(), half.z());
  const auto inside = [&](const Vec3& p) {
    const Vec3 d = p - centre;
    const double along = c * d.x() + s * d.y();    // the box's own x axis
    const double across = -s * d.x() + c * d.y();  // the box's own y axis
    return std::abs(along) <= half.x() + kSurfaceSlack &&
           std::abs(across) <= half.y() + kSurfaceSlack &&
           std::abs(d.z()) <= half.z() + kSurfaceSlack;
  };
  return fill(centre - reach, centre + reach, inside, map);
}

std::unique_ptr<octomap::OcTree> read_map_file(const std::string& path) {
  const auto refuse = [&](const std::string& why) {
    return std::runtime_error("world.map_file '" + path + "': " + why);
  };
  std::ifstream file(path, std::ios::binary);
  if (!file) throw refuse("cannot open the file");
  const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(file)),
                                        std::istreambuf_iterator<char>());
  const auto starts_with = [&](const std::string& prefix) {
    return bytes.size() >= prefix.size() && std::equal(prefix.begin(), prefix.end(), bytes.begin());
  };
  if (starts_with(kBinaryHeader)) {
    try {
      return from_bytes(bytes);
    } catch (const std::exception& e) {
      throw refuse(e.what());
    }
  }
  if (starts_with(kFullHeader)) {
    std::istringstream in(std::string(bytes.begin(), bytes.end()));
    std::unique_ptr<octomap::AbstractOcTree> tree(octomap::AbstractOcTree::read(in));
    if (!tree) throw refuse("OctoMap could not read it as a full (.ot) map");
    auto* occupancy = dynamic_cast<octomap::OcTree*>(tree.get());
    if (occupancy == nullptr) {
      throw refuse("holds a " + tree->getTreeType() + ", not an OcTree");
    }
    tree.release();
    return std::unique_ptr<octomap::OcTree>(occupancy);
  }
  throw refuse("neither an OctoMap binary (.bt) nor a full (.ot) map (first line is not '" +
               kBinaryHeader + "' or '" + kFullHeader + "')");
}

// Walks the node bits of one node of a binary stream and then its inner children, as
// OccupancyOcTreeBase::readBinaryNode does, but bounds-checked and depth-limited: OctoMap reads
// past the end of a truncated stream with unchecked reads, so it is never handed one.
bool walk_binary_node(const std::string& data, std::size_t& pos, unsigned depth,
                      std::uint64_t& nodes) {
  if (data.size() - pos < 2) return false;
  const auto first_four = static_cast<unsigned char>(data[pos]);
  const auto last_four = static_cast<unsigned char>(data[pos + 1]);
  pos += 2;
  unsigned inner_children = 0;
  for (unsigned child = 0; child < 8; ++child) {
    const unsigned byte = child < 4 ? first_four : last_four;
    // Two bits per child, low bit first: 0 unknown, 1 free leaf, 2 occupied leaf, 3 inner node.
    const unsigned pair = (byte >> ((child % 4) * 2)) & 3u;
    if (pair != 0) ++nodes;
    if (pair == 3) ++inner_children;
  }
  // This node's children are at depth + 1; only those above the leaf level may have children.
  if (inner_children > 0 && depth + 1 >= kTreeDepth) return false;
  for (unsigned n = 0; n < inner_children; ++n) {
    if (!walk_binary_node(data, pos, depth + 1, nodes)) return false;
  }
  return true;
}

// Checks the header and the node structure of a binary stream; throws with the reason.
void check_binary_stream(const std::string& text) {
  const auto refuse = [](const std::string& why) {
    return std::runtime_error("not a valid OctoMap binary stream: " + why);
  };
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line) || line.compare(0, kBinaryHeader.size(), kBinaryHeader) != 0) {
    throw refuse("the first line is not '" + kBinaryHeader + "'");
  }
  bool have_size = false, have_resolution = false, have_data = false;
  unsigned long long size = 0;
  double resolution = 0.0;
  while (!have_data && std::getline(in, line)) {
    std::istringstream fields(line);
    std::string keyword;
    if (!(fields >> keyword) || keyword[0] == '#') continue;
    if (keyword == "data") {
      have_data = true;
    } else if (keyword == "size") {
      have_size = static_cast<bool>(fields >> size);
    } else if (keyword == "res") {
      have_resolution = static_cast<bool>(fields >> resolution);
    }
  }
  if (!have_data) throw refuse("the header has no 'data' line");
  if (!have_size) throw refuse("the header has no node count ('size')");
  if (!have_resolution || !(resolution > 0.0) || !std::isfinite(resolution)) {
    throw refuse("the header has no positive resolution ('res')");
  }
  const std::streampos payload = in.tellg();
  std::size_t pos = payload < 0 ? text.size() : static_cast<std::size_t>(payload);
  std::uint64_t nodes = 0;
  if (size > 0) {
    nodes = 1;  // the root
    if (!walk_binary_node(text, pos, 0, nodes)) {
      throw refuse("the node data is truncated or deeper than an OcTree");
    }
  }
  if (nodes != size) {
    throw refuse("the header announces " + std::to_string(size) + " nodes, the data holds " +
                 std::to_string(nodes));
  }
  if (pos != text.size()) {
    throw refuse(std::to_string(text.size() - pos) + " bytes follow the tree");
  }
}

double squared_distance(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  double sum = 0.0;
  for (int a = 0; a < 3; ++a) {
    const double gap = std::max({lo[a] - p[a], 0.0, p[a] - hi[a]});
    sum += gap * gap;
  }
  return sum;
}

}  // namespace

std::size_t rasterise(const Obstacle& o, octomap::OcTree& map) {
  switch (o.kind) {
    case Obstacle::Kind::kBox:
      return fill_box(Vec3(o.center_m[0], o.center_m[1], o.center_m[2]),
                      Vec3(o.size_m[0], o.size_m[1], o.size_m[2]), o.yaw_rad, map);
    case Obstacle::Kind::kCylinder: {
      const double x = o.base_m[0], y = o.base_m[1], r = o.radius_m, h = o.height_m;
      const double r_sq = (r + kSurfaceSlack) * (r + kSurfaceSlack);
      const auto inside = [&](const Vec3& p) {
        const double dx = p.x() - x, dy = p.y() - y;
        return dx * dx + dy * dy <= r_sq && p.z() >= -kSurfaceSlack && p.z() <= h + kSurfaceSlack;
      };
      return fill(Vec3(x - r, y - r, 0.0), Vec3(x + r, y + r, h), inside, map);
    }
    case Obstacle::Kind::kWall: {
      // The rectangle of the segment widened by the thickness, flat-ended at from and to: a box
      // standing on the ground, as long as the segment and turned along it.
      const double dx = o.to_m[0] - o.from_m[0], dy = o.to_m[1] - o.from_m[1];
      const Vec3 centre(o.from_m[0] + 0.5 * dx, o.from_m[1] + 0.5 * dy, 0.5 * o.height_m);
      return fill_box(centre, Vec3(std::hypot(dx, dy), o.thickness_m, o.height_m),
                      std::atan2(dy, dx), map);
    }
  }
  return 0;
}

std::unique_ptr<octomap::OcTree> build_map(const WorldConfig& world) {
  std::unique_ptr<octomap::OcTree> map;
  if (!world.map_file.empty()) {
    map = read_map_file(world.map_file);
  } else {
    if (!(world.resolution_m > 0.0) || !std::isfinite(world.resolution_m)) {
      throw std::runtime_error("world.resolution = " + std::to_string(world.resolution_m) +
                               " must be a positive length");
    }
    map = std::make_unique<octomap::OcTree>(world.resolution_m);
  }
  for (std::size_t i = 0; i < world.obstacles.size(); ++i) {
    try {
      rasterise(world.obstacles[i], *map);
    } catch (const std::exception& e) {
      throw std::runtime_error("world.obstacles[" + std::to_string(i) + "] " + e.what());
    }
  }
  map->updateInnerOccupancy();
  map->prune();
  return map;
}

std::vector<std::uint8_t> to_bytes(const octomap::OcTree& map) {
  std::ostringstream out(std::ios::out | std::ios::binary);
  if (!map.writeBinaryConst(out)) throw std::runtime_error("OctoMap could not write the map");
  const std::string text = out.str();
  return std::vector<std::uint8_t>(text.begin(), text.end());
}

std::unique_ptr<octomap::OcTree> from_bytes(const std::vector<std::uint8_t>& bytes) {
  const std::string text(bytes.begin(), bytes.end());
  check_binary_stream(text);
  // The resolution given here is replaced by the stream's.
  auto map = std::make_unique<octomap::OcTree>(0.1);
  std::istringstream in(text, std::ios::in | std::ios::binary);
  if (!map->readBinary(in)) {
    throw std::runtime_error("not a valid OctoMap binary stream: OctoMap refused it");
  }
  return map;
}

Clearance::Clearance(const octomap::OcTree& map, double search_radius_m)
    : search_radius_m_(search_radius_m) {
  if (!(search_radius_m >= 0.0)) {
    throw std::invalid_argument("Clearance: the search radius must not be negative");
  }
  std::vector<Cube> leaves;
  for (auto it = map.begin_leafs(), end = map.end_leafs(); it != end; ++it) {
    if (!map.isNodeOccupied(*it)) continue;
    // getX() and friends are double; getCoordinate() would round the centre to float.
    const Vec3 centre(it.getX(), it.getY(), it.getZ());
    const double half = 0.5 * it.getSize();
    leaves.push_back({centre - Vec3::Constant(half), centre + Vec3::Constant(half)});
  }
  leaf_count_ = leaves.size();
  if (leaves.empty()) return;

  Vec3 lo = leaves.front().min, hi = leaves.front().max;
  for (const Cube& c : leaves) {
    lo = lo.cwiseMin(c.min);
    hi = hi.cwiseMax(c.max);
  }
  // Half-metre cells hold a few hundred voxels of a 5 cm map at most while a 3 m search visits
  // at most 15^3 of them; a very large map gets coarser cells to bound the grid's memory.
  constexpr double kMaxCells = 4.0e6;
  cell_m_ = std::max(0.5, map.getResolution());
  const Vec3 extent = hi - lo;
  while ((std::floor(extent.x() / cell_m_) + 1) * (std::floor(extent.y() / cell_m_) + 1) *
             (std::floor(extent.z() / cell_m_) + 1) >
         kMaxCells) {
    cell_m_ *= 2.0;
  }
  grid_min_ = lo;
  for (int a = 0; a < 3; ++a) cells_[a] = static_cast<long>(std::floor(extent[a] / cell_m_)) + 1;

  const auto cell_range = [&](const Cube& c, int a) {
    const auto clamp = [&](double x) {
      return std::clamp(static_cast<long>(std::floor((x - grid_min_[a]) / cell_m_)), 0L,
                        cells_[a] - 1);
    };
    return std::make_pair(clamp(c.min[a]), clamp(c.max[a]));
  };
  const auto for_each_cell = [&](const Cube& c, auto&& visit) {
    const auto [x0, x1] = cell_range(c, 0);
    const auto [y0, y1] = cell_range(c, 1);
    const auto [z0, z1] = cell_range(c, 2);
    for (long x = x0; x <= x1; ++x)
      for (long y = y0; y <= y1; ++y)
        for (long z = z0; z <= z1; ++z)
          visit(static_cast<std::size_t>((x * cells_[1] + y) * cells_[2] + z));
  };
  // Counting sort of the cubes by cell: one pass to count, one to place.
  const std::size_t cell_count = static_cast<std::size_t>(cells_[0] * cells_[1] * cells_[2]);
  cell_start_.assign(cell_count + 1, 0);
  for (const Cube& c : leaves) for_each_cell(c, [&](std::size_t i) { ++cell_start_[i + 1]; });
  for (std::size_t i = 0; i < cell_count; ++i) cell_start_[i + 1] += cell_start_[i];
  cubes_.resize(cell_start_.back());
  std::vector<std::uint32_t> next(cell_start_.begin(), cell_start_.end() - 1);
  for (const Cube& c : leaves) for_each_cell(c, [&](std::size_t i) { cubes_[next[i]++] = c; });
}

double Clearance::distance_to_nearest(const math::Vec3& p) const {
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  if (!p.allFinite()) return std::numeric_limits<double>::quiet_NaN();
  if (cubes_.empty()) return kInfinity;
  const Vec3 grid_max = grid_min_ + cell_m_ * Vec3(cells_[0], cells_[1], cells_[2]);
  double best_sq = search_radius_m_ * search_radius_m_;
  if (squared_distance(p, grid_min_, grid_max) > best_sq) return kInfinity;

  long centre[3];
  for (int a = 0; a < 3; ++a) {
    centre[a] = static_cast<long>(std::floor((p[a] - grid_min_[a]) / cell_m_));
  }
  bool found = false;
  const auto visit = [&](long x, long y, long z) {
    const Vec3 cell_lo = grid_min_ + cell_m_ * Vec3(x, y, z);
    if (squared_distance(p, cell_lo, cell_lo + Vec3::Constant(cell_m_)) > best_sq) return;
    const std::size_t i = static_cast<std::size_t>((x * cells_[1] + y) * cells_[2] + z);
    for (std::uint32_t n = cell_start_[i]; n < cell_start_[i + 1]; ++n) {
      const double d_sq = squared_distance(p, cubes_[n].min, cubes_[n].max);
      if (d_sq <= best_sq) {
        best_sq = d_sq;
        found = true;
      }
    }
  };
  // Shell k holds the cells k steps away (Chebyshev) from the point's cell; every point in it is
  // at least (k - 1) cells away, so once that exceeds the best distance no later shell can win.
  const long last_shell = static_cast<long>(std::ceil(search_radius_m_ / cell_m_)) + 1;
  for (long k = 0; k <= last_shell; ++k) {
    const double bound = (k - 1) * cell_m_;
    if (k > 0 && bound * bound > best_sq) break;
    if (found && best_sq == 0.0) break;
    const long x0 = std::max(centre[0] - k, 0L), x1 = std::min(centre[0] + k, cells_[0] - 1);
    const long y0 = std::max(centre[1] - k, 0L), y1 = std::min(centre[1] + k, cells_[1] - 1);
    for (long x = x0; x <= x1; ++x) {
      for (long y = y0; y <= y1; ++y) {
        const bool on_side = std::abs(x - centre[0]) == k || std::abs(y - centre[1]) == k;
        if (on_side) {
          // A side of the shell: the whole column.
          const long z0 = std::max(centre[2] - k, 0L), z1 = std::min(centre[2] + k, cells_[2] - 1);
          for (long z = z0; z <= z1; ++z) visit(x, y, z);
        } else {
          // Inside the shell's footprint: only its top and bottom caps.
          for (const long z : {centre[2] - k, centre[2] + k}) {
            if (z >= 0 && z < cells_[2]) visit(x, y, z);
          }
        }
      }
    }
  }
  return found ? std::sqrt(best_sq) : kInfinity;
}

double Clearance::clearance(const math::Vec3& p, double vehicle_radius_m) const {
  return distance_to_nearest(p) - vehicle_radius_m;
}

namespace {
// Distance along origin + t * direction at which the ray enters the cube [lo, hi] (slab method);
// 0 when the origin is inside.
double entry_distance(const math::Vec3& origin, const math::Vec3& direction, const math::Vec3& lo,
                      const math::Vec3& hi) {
  double enter = 0.0;
  for (int a = 0; a < 3; ++a) {
    if (direction[a] == 0.0) continue;
    const double t_lo = (lo[a] - origin[a]) / direction[a];
    const double t_hi = (hi[a] - origin[a]) / direction[a];
    enter = std::max(enter, std::min(t_lo, t_hi));
  }
  return enter;
}
}  // namespace

std::optional<double> first_occupied(const octomap::OcTree& map, const math::Vec3& origin,
                                     const math::Vec3& direction, double start_m,
                                     double max_range_m) {
  if (!(start_m < max_range_m)) return std::nullopt;
  const math::Vec3 from = origin + start_m * direction;
  const double res = map.getResolution();
  // castRay stops at the first voxel whose centre is farther than its limit. A voxel entered
  // within the range has its centre at most half a voxel diagonal (0.87 res) beyond the entry
  // point, so a limit one voxel past the range sees every such voxel; the exact entry decides.
  octomap::point3d end;
  const bool occupied = map.castRay(
      octomap::point3d(static_cast<float>(from.x()), static_cast<float>(from.y()),
                       static_cast<float>(from.z())),
      octomap::point3d(static_cast<float>(direction.x()), static_cast<float>(direction.y()),
                       static_cast<float>(direction.z())),
      end, /*ignoreUnknownCells=*/true, max_range_m - start_m + res);
  if (!occupied) return std::nullopt;
  // end is the centre of the hit voxel (keyToCoord per axis is double; the point3d overload
  // would round to float); never less than start_m (a voxel straddling it touches the start).
  const octomap::OcTreeKey key = map.coordToKey(end);
  const math::Vec3 centre(map.keyToCoord(key[0]), map.keyToCoord(key[1]), map.keyToCoord(key[2]));
  const math::Vec3 half = math::Vec3::Constant(0.5 * res);
  const double range =
      std::max(start_m, entry_distance(origin, direction, centre - half, centre + half));
  if (range <= max_range_m) return range;
  return std::nullopt;
}

}  // namespace uav::world
