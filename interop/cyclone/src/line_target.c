#include "line_target.h"

#include <math.h>

/* math::kPi of common/include/uav/math.hpp. */
static const double k_pi = 3.14159265358979323846;

double uav_wrap_angle(double angle_rad) {
  double a = fmod(angle_rad + k_pi, 2.0 * k_pi);
  if (a <= 0.0) a += 2.0 * k_pi;
  return a - k_pi;
}

/* std::max(a, b) and std::min(a, b) exactly: (a < b) ? b : a and (b < a) ? b : a. */
static double max_of(double a, double b) { return (a < b) ? b : a; }
static double min_of(double a, double b) { return (b < a) ? b : a; }

/* ScriptedTarget::point_at_along(u) for a line: start + heading_to_world(heading, (u, 0)). The
 * lateral offset of a line is 0.0, but it goes through the same products and sums as in the C++
 * (math::heading_to_world), so every rounding and every signed zero is the same. */
static void point_at_along(const struct uav_line_target *t, double u, double *x_m, double *y_m) {
  const double lateral = 0.0;
  const double c = cos(t->heading_rad), s = sin(t->heading_rad);
  const double world_x = c * u - s * lateral;
  const double world_y = s * u + c * lateral;
  *x_m = t->start_m[0] + world_x;
  *y_m = t->start_m[1] + world_y;
}

struct uav_target_sample uav_line_target_at(const struct uav_line_target *t, double time_s) {
  struct uav_target_sample out;
  const double walking = max_of(0.0, time_s - t->start_delay_s);
  const double s = t->speed_mps * walking;
  const double u = s;       /* along_at_arc: a line's arc length is its along-track coordinate */
  const double slope = 0.0; /* lateral_slope of a line */
  const double curvature = 0.0; /* lateral_curvature of a line */
  const double norm = sqrt(1.0 + slope * slope);
  double x = 0.0, y = 0.0;
  point_at_along(t, u, &x, &y);
  out.position_m[0] = x;
  out.position_m[1] = y;
  out.position_m[2] = 0.0;
  out.yaw_rad = uav_wrap_angle(t->heading_rad + atan2(slope, 1.0));
  const bool moving = time_s >= t->start_delay_s && t->speed_mps > 0.0;
  const double speed = moving ? t->speed_mps : 0.0;
  out.velocity_mps[0] = speed * cos(out.yaw_rad);
  out.velocity_mps[1] = speed * sin(out.yaw_rad);
  out.velocity_mps[2] = 0.0;
  /* Signed curvature y'' / (1 + y'^2)^(3/2); yaw rate = speed * curvature (zero on a line). */
  out.yaw_rate_radps = speed * curvature / (norm * norm * norm);
  out.path_length_m = s;
  out.finished = false;
  return out;
}

size_t uav_line_target_path(const struct uav_line_target *t, double length_m, double spacing_m,
                            double *x_m, double *y_m, size_t capacity) {
  size_t n = 0;
  const double end = min_of(length_m, t->max_arc_m);
  /* The arc length accumulates spacing_m as the C++ loop does (not i * spacing_m), so the points
   * carry the same rounding. */
  for (double s = 0.0; s <= end + 1e-9; s += spacing_m) {
    if (n < capacity) point_at_along(t, s, &x_m[n], &y_m[n]);
    ++n;
  }
  return n;
}
