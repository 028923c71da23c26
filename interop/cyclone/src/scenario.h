/* The part of a scenario YAML (deploy/scenarios/NAME.yaml) the Cyclone programs need, read with
 * libyaml. Defaults and ranges are those of the scenario loader (common/src/scenario.cpp); a key
 * this code does not read is left to `uav_scenario check`, which run.sh calls before any service
 * starts. */
#ifndef UAV_CYCLONE_SCENARIO_H
#define UAV_CYCLONE_SCENARIO_H

#include <stdbool.h>
#include <stdint.h>

enum uav_target_kind { UAV_TARGET_LINE, UAV_TARGET_SINE, UAV_TARGET_PLANNER };

#define UAV_MAX_ROLES 16
#define UAV_ROLE_NAME_SIZE 33 /* string<32> of the IDL, terminated */

struct uav_scenario {
  char file[1024];
  /* run */
  double duration_s;      /* [s] */
  double rate_hz;         /* [Hz] */
  bool realtime;          /* run.mode: false = lockstep */
  uint32_t vehicle_id;    /* [-] */
  double ready_timeout_s; /* [s] */
  uint32_t observers;     /* [-] services named observer... the run waits for */
  /* target */
  enum uav_target_kind target_kind;
  double target_start_m[2];    /* [m] world frame */
  double target_heading_rad;   /* [rad] */
  double target_speed_mps;     /* [m/s] */
  double target_start_delay_s; /* [s] */
  uint32_t target_seed;        /* [-] */
  /* services: the role names, in file order */
  char roles[UAV_MAX_ROLES][UAV_ROLE_NAME_SIZE];
  int n_roles;
};

/* Loads `path`. On a bad or missing value prints "PROGRAM: FILE[:LINE]: KEY ..." naming the
 * file, key and value, and returns false (the caller exits 2). */
bool uav_scenario_load(const char *path, struct uav_scenario *out);

#endif
