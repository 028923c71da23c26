/* uav_cyclone_target: the target role of scenario 1 (a line) on Cyclone DDS, in C. A stand-in
 * for uav_target_scripted speaking the same topics and protocol, so a run with it records the
 * same bytes (tests/integration/test_interop.py). Built twice: against the real IDL, and as
 * uav_cyclone_target_mismatch against a copy with one more field in TargetState, which the run
 * must refuse by its type hash. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "line_target.h"
#include "protocol.h"
#include "scenario.h"
#include "type_hashes.h"
#include "uav_msgs.h"

/* The IDL bound of TargetPath's x_m and y_m (serve.cpp's kMaxPathPoints). */
#define MAX_PATH_POINTS 8192

/* Seconds every writer gets to be acknowledged at the end (serve.cpp: lockstep::finish 2.0). */
static const double k_flush_timeout_s = 2.0;

/* --ports: one line per port, as the Fast DDS services print theirs:
 * reads|writes TOPIC TYPE TICK NEED NOTE. */
static const char *k_ports =
    "reads sim/clock uav::msg::SimClock current required each tick, and the end of the run\n"
    "writes target/state uav::msg::TargetState - - each tick, tagged with the clock's tick: its "
    "answer\n"
    "writes target/path uav::msg::TargetPath - - latched, once\n"
    "writes sim/ack/target uav::msg::LockstepAck - - ready (-1)\n";

static void usage(FILE *to) {
  fprintf(to,
          "%s: the walking person of scenario 1 on a line, on Cyclone DDS (C).\n"
          "  reads   sim/clock (each tick), sim/hello\n"
          "  writes  target/state (each tick, tagged with the clock's tick), target/path\n"
          "          (latched, once), sim/ack/target (-1 when ready), sim/hello; target/state of\n"
          "          tick k answers tick k\n"
          "          answers tick k\n"
          "  The target is a function of simulation time only (services/target/src/scripted.cpp\n"
          "  for target.type = line); a sine or the planner is refused.\n"
          "  A sample that does not decode is dropped and logged by Cyclone DDS (topic, type);\n"
          "  an invalid one (NaN, a tick < -1) is refused and logged, at most once a second.\n"
          "\nOptions:\n"
          "  --scenario FILE  scenario YAML (required)\n"
          "  --domain N       DDS domain id (default: $UAV_DOMAIN, else 0)\n"
          "  --out DIR        run directory (default: .); accepted for the common command line,\n"
          "                   nothing is written there\n"
          "  --run-id ID      the run: every DDS entity joins the partition uav/ID\n"
          "  --qos FILE       accepted for the common command line and ignored: the QoS\n"
          "                   profiles are built in (deploy/qos/profiles.xml rebuilt for Cyclone)\n"
          "  --ports          the ports, one per line: reads|writes TOPIC TYPE TICK NEED NOTE\n"
          "  --help           this text\n"
          "Exit status: 0 at the end of the run, 2 for a bad option or scenario, 1 otherwise.\n",
          uav_program);
}

static bool parse_domain(const char *text, int *out) {
  char *end = NULL;
  errno = 0;
  const long d = strtol(text, &end, 10);
  if (end == text || *end != '\0' || errno != 0 || d < 0 || d > 232) return false;
  *out = (int)d;
  return true;
}

/* Why a sim/clock sample is refused, as invalid_reason(SimClock) of the C++ readers; NULL if valid.
 */
static const char *invalid_clock(const uav_msg_SimClock *c) {
  if (c->tick < -1) return "tick < -1";
  if (!(c->time_s >= 0.0 && c->time_s <= 1e9)) return "time_s is not a finite time >= 0";
  if (!(c->dt_s >= 1e-6 && c->dt_s <= 10.0)) return "dt_s out of (0, 10] s";
  return NULL;
}

/* The latched TargetPath as serve.cpp builds it: tick -1, the planner's name and seed, the points
 * decimated evenly to the IDL bound (the ends kept). */
static bool write_path(struct uav_node *node, struct uav_port *writer,
                       const struct uav_line_target *target, const struct uav_scenario *s,
                       double walk_m) {
  const double length_m = walk_m < 400.0 ? walk_m : 400.0; /* std::min(walk_m, 400.0) */
  const size_t n = uav_line_target_path(target, length_m, 0.05, NULL, NULL, 0);
  double *x = malloc(sizeof(double) * (n > 0 ? n : 1));
  double *y = malloc(sizeof(double) * (n > 0 ? n : 1));
  double *out_x = malloc(sizeof(double) * MAX_PATH_POINTS);
  double *out_y = malloc(sizeof(double) * MAX_PATH_POINTS);
  if (x == NULL || y == NULL || out_x == NULL || out_y == NULL) {
    uav_log("out of memory for a path of %zu points", n);
    free(x);
    free(y);
    free(out_x);
    free(out_y);
    return false;
  }
  uav_line_target_path(target, length_m, 0.05, x, y, n);
  const size_t stride = n / MAX_PATH_POINTS + 1;
  uint32_t m = 0;
  for (size_t i = 0; i < n; i += stride) {
    out_x[m] = x[i];
    out_y[m] = y[i];
    ++m;
  }
  if (n > 0 && (n - 1) % stride != 0 && m < MAX_PATH_POINTS) {
    out_x[m] = x[n - 1];
    out_y[m] = y[n - 1];
    ++m;
  }
  uav_msg_TargetPath path;
  memset(&path, 0, sizeof path);
  path.vehicle_id = s->vehicle_id;
  path.tick = -1;
  uav_copy_string(path.planner, sizeof path.planner, "line");
  path.seed = s->target_seed;
  path.x_m._buffer = out_x;
  path.y_m._buffer = out_y;
  path.x_m._length = path.x_m._maximum = m;
  path.y_m._length = path.y_m._maximum = m;
  path.x_m._release = path.y_m._release = false;
  const bool ok = uav_node_write(node, writer, &path);
  free(x);
  free(y);
  free(out_x);
  free(out_y);
  return ok;
}

static bool write_state(struct uav_node *node, struct uav_port *writer,
                        const struct uav_line_target *target, const uav_msg_SimClock *clock) {
  const struct uav_target_sample t = uav_line_target_at(target, clock->time_s);
  uav_msg_TargetState m;
  memset(&m, 0, sizeof m); /* the mismatch build's extra field stays 0 */
  m.vehicle_id = node->vehicle_id;
  m.tick = clock->tick;
  m.time_s = clock->time_s;
  for (int i = 0; i < 3; ++i) {
    m.position_m[i] = t.position_m[i];
    m.velocity_mps[i] = t.velocity_mps[i];
  }
  m.yaw_rad = t.yaw_rad;
  m.yaw_rate_radps = t.yaw_rate_radps;
  m.path_length_m = t.path_length_m;
  m.finished = t.finished;
  return uav_node_write(node, writer, &m);
}

/* Answers every sim/clock sample until end_of_run. Returns false on a failure or a stop. */
static bool serve(struct uav_node *node, struct uav_port *clock, struct uav_port *state,
                  const struct uav_line_target *target) {
  enum { kBatch = 64 };
  const dds_entity_t waitset = dds_create_waitset(node->participant);
  const dds_entity_t readable = dds_create_readcondition(clock->entity, DDS_ANY_STATE);
  dds_waitset_attach(waitset, readable, 0);
  uint64_t refused = 0;
  double last_refusal_log_s = -1e9, last_hello_poll_s = uav_now_s();
  bool ok = true, done = false;
  while (ok && !done) {
    if (uav_stop_requested()) {
      uav_log("stopped before the end of the run");
      ok = false;
      break;
    }
    dds_waitset_wait(waitset, NULL, 0, DDS_MSECS(50));
    /* A service that joins late (a restart) is type-checked too. */
    if (uav_now_s() - last_hello_poll_s > 0.5) {
      ok = uav_node_poll_hellos(node);
      last_hello_poll_s = uav_now_s();
    }
    uav_msg_SimClock samples[kBatch];
    void *pointers[kBatch];
    dds_sample_info_t infos[kBatch];
    for (int i = 0; i < kBatch; ++i) pointers[i] = &samples[i];
    dds_return_t n = 0;
    while (ok && !done && (n = dds_take(clock->entity, pointers, infos, kBatch, kBatch)) > 0) {
      for (dds_return_t i = 0; i < n && ok; ++i) {
        if (!infos[i].valid_data) continue;
        const uav_msg_SimClock *c = &samples[i];
        if (c->vehicle_id != node->vehicle_id) continue;
        const char *why = invalid_clock(c);
        if (why != NULL) {
          ++refused;
          if (uav_now_s() - last_refusal_log_s >= 1.0) {
            uav_log("refused %llu sample(s) on sim/clock: %s", (unsigned long long)refused, why);
            last_refusal_log_s = uav_now_s();
          }
          continue;
        }
        if (c->end_of_run) {
          done = true;
          break;
        }
        /* Its target/state tagged k is its answer to tick k (announced in the hello). */
        ok = write_state(node, state, target, c);
      }
    }
    if (n < 0) {
      uav_log("take on sim/clock failed: %s", dds_strretcode(n));
      ok = false;
    }
  }
  dds_delete(waitset);
  return ok && done;
}

int main(int argc, char **argv) {
  uav_set_program(argv[0]);
  const char *scenario_file = NULL;
  int domain = 0;
  const char *env_domain = getenv("UAV_DOMAIN");
  if (env_domain != NULL && !parse_domain(env_domain, &domain)) {
    uav_log("UAV_DOMAIN=%s is not a domain id in [0, 232]", env_domain);
    return 2;
  }
  for (int i = 1; i < argc; ++i) {
    const char *a = argv[i];
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      usage(stdout);
      return 0;
    }
    if (strcmp(a, "--ports") == 0) {
      fputs(k_ports, stdout);
      return 0;
    }
    const bool takes_value = strcmp(a, "--scenario") == 0 || strcmp(a, "--domain") == 0 ||
                             strcmp(a, "--out") == 0 || strcmp(a, "--qos") == 0 ||
                             strcmp(a, "--run-id") == 0;
    if (!takes_value) {
      uav_log("unknown option %s", a);
      usage(stderr);
      return 2;
    }
    if (i + 1 >= argc) {
      uav_log("%s needs a value", a);
      usage(stderr);
      return 2;
    }
    const char *v = argv[++i];
    if (strcmp(a, "--scenario") == 0) {
      scenario_file = v;
    } else if (strcmp(a, "--domain") == 0 && !parse_domain(v, &domain)) {
      uav_log("--domain %s is not a domain id in [0, 232]", v);
      return 2;
    } else if (strcmp(a, "--run-id") == 0 && !uav_set_run_id(v)) {
      uav_log("--run-id %s: at most 64 letters, digits, '-', '_' or '.'", v);
      return 2;
    }
  }
  if (scenario_file == NULL) {
    uav_log("--scenario FILE is required");
    usage(stderr);
    return 2;
  }
  struct uav_scenario s;
  if (!uav_scenario_load(scenario_file, &s)) return 2;
  if (s.target_kind != UAV_TARGET_LINE) {
    uav_log(
        "%s: target.type = %s: %s walks a line only (use uav_target_scripted for a sine, "
        "uav_target_planner for the planner)",
        s.file, s.target_kind == UAV_TARGET_SINE ? "sine" : "planner", uav_program);
    return 2;
  }

  uav_install_signal_handlers();
  uav_install_cyclone_log();
  /* scripted_node.cpp: the walk the run needs, and the path published up to 400 m of it. */
  const double walk_m = s.target_speed_mps * s.duration_s + 10.0;
  const struct uav_line_target target = {
      .start_m = {s.target_start_m[0], s.target_start_m[1]},
      .heading_rad = s.target_heading_rad,
      .speed_mps = s.target_speed_mps,
      .start_delay_s = s.target_start_delay_s,
      .max_arc_m = walk_m,
  };

  struct uav_node node;
  if (!uav_node_init(&node, domain, "target", s.vehicle_id, s.realtime)) return 1;
  struct uav_port *clock = uav_node_port(&node, "sim/clock", &uav_msg_SimClock_desc,
                                         UAV_TYPE_HASH_SimClock, false, NULL);
  struct uav_port *state = uav_node_port(&node, "target/state", &uav_msg_TargetState_desc,
                                         UAV_TYPE_HASH_TargetState, true, NULL);
  if (state != NULL) state->answers = true;
  struct uav_port *path = uav_node_port(&node, "target/path", &uav_msg_TargetPath_desc,
                                        UAV_TYPE_HASH_TargetPath, true, NULL);
  /* The role's own ack topic: a role answers only as itself (docs/ARCHITECTURE.md). */
  struct uav_port *ack = uav_node_port(&node, "sim/ack/target", &uav_msg_LockstepAck_desc,
                                       UAV_TYPE_HASH_LockstepAck, true, NULL);
  if (clock == NULL || state == NULL || path == NULL || ack == NULL ||
      !write_path(&node, path, &target, &s, walk_m) || !uav_node_hello(&node, false) ||
      !uav_node_ready(&node, (const char(*)[33])s.roles, s.n_roles, s.observers, s.ready_timeout_s,
                      ack)) {
    uav_node_abort(&node);
    return 1;
  }
  if (!serve(&node, clock, state, &target)) {
    uav_node_abort(&node);
    return 1;
  }
  uav_node_finish(&node, k_flush_timeout_s);
  return 0;
}
