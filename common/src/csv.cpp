#include "uav/csv.hpp"

#include <cstdio>

namespace uav::csv {
namespace {

void append(std::string& row, const std::string& f) {
  if (!row.empty()) row += ',';
  row += f;
}

void append(std::string& row, const math::Vec3& v) {
  for (int i = 0; i < 3; ++i) append(row, field(v[i]));
}

}  // namespace

std::string field(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string vehicle_state_header(bool keyed) {
  return std::string(keyed ? "vehicle_id," : "") +
         "tick,time_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,roll_rad,pitch_rad,yaw_rad,"
         "p_radps,q_radps,r_radps,roll_rate_radps,pitch_rate_radps,yaw_rate_radps,"
         "motors_cut,command_tick";
}

std::string vehicle_state_row(const VehicleSample& v, std::optional<std::uint32_t> vehicle_id) {
  std::string row;
  if (vehicle_id) append(row, field(*vehicle_id));
  append(row, field(v.tick));
  append(row, field(v.time_s));
  append(row, v.position_m);
  append(row, v.velocity_mps);
  append(row, v.euler_rad);
  append(row, v.body_rates_radps);
  append(row, v.euler_rates_radps);
  append(row, field(v.motors_cut));
  append(row, field(v.command_tick));
  return row;
}

}  // namespace uav::csv
