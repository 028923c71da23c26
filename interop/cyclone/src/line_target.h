/* The scripted line target of scenario 1: a person walking a straight line at constant speed.
 * The same arithmetic, in the same order and with the same libm calls, as ScriptedTarget
 * (services/target/src/scripted.cpp) for target.type = line, so a run with this target records
 * the same bytes as a run with uav_target_scripted. */
#ifndef UAV_CYCLONE_LINE_TARGET_H
#define UAV_CYCLONE_LINE_TARGET_H

#include <stdbool.h>
#include <stddef.h>

struct uav_line_target {
  double start_m[2];    /* [m] world frame */
  double heading_rad;   /* [rad] direction of travel */
  double speed_mps;     /* [m/s] */
  double start_delay_s; /* [s] stands still this long first */
  double max_arc_m;     /* [m] the longest walk the run needs (ScriptedTarget's max_arc_m) */
};

struct uav_target_sample {
  double position_m[3];   /* [m] world frame, z = 0 */
  double velocity_mps[3]; /* [m/s] */
  double yaw_rad;         /* [rad] */
  double yaw_rate_radps;  /* [rad/s] */
  double path_length_m;   /* [m] arc length walked */
  bool finished;          /* a line never finishes */
};

/* ScriptedTarget::at(time_s). */
struct uav_target_sample uav_line_target_at(const struct uav_line_target *t, double time_s);

/* ScriptedTarget::path(length_m, spacing_m): points every spacing_m up to arc length
 * min(length_m, max_arc_m). Writes at most `capacity` points into x_m, y_m and returns how many
 * the path has (which may exceed capacity: call again with a larger buffer). */
size_t uav_line_target_path(const struct uav_line_target *t, double length_m, double spacing_m,
                            double *x_m, double *y_m, size_t capacity);

/* math::wrap_angle: an angle wrapped to (-pi, pi]. */
double uav_wrap_angle(double angle_rad);

#endif
