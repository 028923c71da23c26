/* uav_cyclone_observer: a passive observer of a run on Cyclone DDS (C). It says hello as a
 * service named observer..., answers readiness (tick -1) so that a run with run.observers: 1 waits
 * for it before tick 0, never answers a tick (it is not on the lockstep's critical path), records
 * the tick of every vehicle/state sample of its vehicle, and at the end of the run writes what it
 * received: first and last tick, count, and the ticks it missed. */
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "common.h"
#include "protocol.h"
#include "type_hashes.h"
#include "uav_msgs.h"

static const double k_flush_timeout_s = 2.0;
/* After end_of_run, how long the last vehicle/state samples may still be on their way: they come
 * from another writer than sim/clock, so they are not ordered with the end marker. */
static const double k_tail_timeout_s = 2.0;
/* At most this many missing ticks are listed one by one in the result (all are counted). */
enum { kMaxListedMissing = 1000 };

/* --ports, as the Fast DDS services print theirs: reads|writes TOPIC TYPE TICK NEED NOTE. */
static const char *k_ports =
    "reads sim/clock uav::msg::SimClock newest optional the end of the run\n"
    "reads vehicle/state uav::msg::VehicleState every optional every tick, recorded\n"
    "writes sim/ack/observer uav::msg::LockstepAck - - ready (-1)\n";

static void usage(FILE *to) {
  fprintf(to,
          "%s: a passive observer of a run, on Cyclone DDS (C).\n"
          "  reads   sim/clock (for the end of the run), vehicle/state (every tick), sim/hello\n"
          "  writes  sim/ack/observer (-1 once ready; it never answers a tick), sim/hello\n"
          "  Start it before the run, on the run's domain; a scenario with run.observers: 1 waits\n"
          "  for it before tick 0. At the end of the run it writes a JSON summary of the\n"
          "  vehicle/state ticks it received (first, last, count, missing) and exits 0.\n"
          "\nOptions:\n"
          "  --domain N          DDS domain id (default: $UAV_DOMAIN, else 0)\n"
          "  --out FILE|DIR      the JSON summary; a directory gets NAME.json with '/' as '_'\n"
          "                      (default: .)\n"
          "  --vehicle-id ID     the vehicle to observe (default: 1)\n"
          "  --run-id ID         the run to observe: its DDS partition is uav/ID\n"
          "  --name NAME         its service name, starting with \"observer\" (default:\n"
          "                      observer/cyclone)\n"
          "  --wait-roles LIST   comma-separated roles whose hello it waits for before it answers\n"
          "                      ready (default: dynamics: its hello comes once its writers\n"
          "                      exist, so no tick can be missed after that)\n"
          "  --ready-timeout S   give up if not ready within S seconds (default: 60)\n"
          "  --ports             the ports, one per line: reads|writes TOPIC TYPE TICK NEED "
          "NOTE\n"
          "  --help              this text\n"
          "Exit status: 0 at the end of the run, 2 for a bad option, 1 otherwise.\n",
          uav_program);
}

/* The ticks received, as a growable array of flags indexed by tick. */
struct tick_record {
  pthread_mutex_t lock;
  uint32_t vehicle_id;
  unsigned char *seen;
  int64_t capacity;
  int64_t first, last; /* -1 before the first sample */
  uint64_t count;      /* samples received, duplicates included */
  uint64_t duplicates;
  uint64_t refused;
  uint64_t other_vehicles;
  double last_refusal_log_s;
};

/* Why a vehicle/state sample is refused, as invalid_reason(VehicleState) of the C++ readers. */
static const char *invalid_state(const uav_msg_VehicleState *m) {
  const double pi = 3.14159265358979323846 + 1e-6; /* validate.hpp's kAngleSlack_rad */
  if (m->tick < -1) return "tick < -1";
  if (!(m->time_s >= 0.0 && m->time_s <= 1e9)) return "time_s is not a finite time >= 0";
  for (int i = 0; i < 3; ++i) {
    if (!(m->position_m[i] >= -1e5 && m->position_m[i] <= 1e5)) return "position_m out of range";
    if (!(m->velocity_mps[i] >= -1e3 && m->velocity_mps[i] <= 1e3)) {
      return "velocity_mps out of range";
    }
    if (!(m->euler_rad[i] >= -pi && m->euler_rad[i] <= pi)) {
      return "euler_rad outside the ZYX ranges";
    }
    if (!(m->body_rates_radps[i] >= -1e4 && m->body_rates_radps[i] <= 1e4)) return "body rates";
    if (!isfinite(m->euler_rates_radps[i])) return "euler_rates_radps not finite";
  }
  if (fabs(m->euler_rad[1]) > pi / 2) return "euler_rad outside the ZYX ranges";
  return NULL;
}

static void record_tick(struct tick_record *r, int64_t tick) {
  if (tick < 0) return;
  if (tick >= r->capacity) {
    int64_t capacity = r->capacity > 0 ? r->capacity : 4096;
    while (capacity <= tick) capacity *= 2;
    unsigned char *seen = realloc(r->seen, (size_t)capacity);
    if (seen == NULL) {
      uav_log("out of memory recording tick %lld", (long long)tick);
      return;
    }
    memset(seen + r->capacity, 0, (size_t)(capacity - r->capacity));
    r->seen = seen;
    r->capacity = capacity;
  }
  ++r->count;
  if (r->seen[tick]) ++r->duplicates;
  r->seen[tick] = 1;
  if (r->first < 0 || tick < r->first) r->first = tick;
  if (tick > r->last) r->last = tick;
}

/* Takes every vehicle/state sample as it is delivered, on Cyclone's thread: the reader keeps
 * only the last 64 (profile control) and this observer does not slow the run down, so it must
 * never let them pile up. */
static void on_vehicle_state(dds_entity_t reader, void *arg) {
  enum { kBatch = 64 };
  struct tick_record *r = arg;
  uav_msg_VehicleState samples[kBatch];
  void *pointers[kBatch];
  dds_sample_info_t infos[kBatch];
  for (int i = 0; i < kBatch; ++i) pointers[i] = &samples[i];
  dds_return_t n;
  pthread_mutex_lock(&r->lock);
  while ((n = dds_take(reader, pointers, infos, kBatch, kBatch)) > 0) {
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      if (samples[i].vehicle_id != r->vehicle_id) {
        ++r->other_vehicles;
        continue;
      }
      const char *why = invalid_state(&samples[i]);
      if (why != NULL) {
        ++r->refused;
        if (uav_now_s() - r->last_refusal_log_s >= 1.0) {
          uav_log("refused %llu sample(s) on vehicle/state so far: %s",
                  (unsigned long long)r->refused, why);
          r->last_refusal_log_s = uav_now_s();
        }
        continue;
      }
      record_tick(r, samples[i].tick);
    }
  }
  pthread_mutex_unlock(&r->lock);
}

static bool parse_long(const char *text, long min, long max, long *out) {
  char *end = NULL;
  errno = 0;
  const long v = strtol(text, &end, 10);
  if (end == text || *end != '\0' || errno != 0 || v < min || v > max) return false;
  *out = v;
  return true;
}

/* The end_of_run tick from sim/clock, or -1 on a stop signal or a failure. */
static int64_t wait_end_of_run(struct uav_node *node, struct uav_port *clock) {
  enum { kBatch = 64 };
  const dds_entity_t waitset = dds_create_waitset(node->participant);
  const dds_entity_t readable = dds_create_readcondition(clock->entity, DDS_ANY_STATE);
  dds_waitset_attach(waitset, readable, 0);
  int64_t end_tick = -1;
  double last_hello_poll_s = uav_now_s();
  while (end_tick < 0 && !uav_stop_requested()) {
    dds_waitset_wait(waitset, NULL, 0, DDS_MSECS(50));
    if (uav_now_s() - last_hello_poll_s > 0.5) {
      if (!uav_node_poll_hellos(node)) break;
      last_hello_poll_s = uav_now_s();
    }
    uav_msg_SimClock samples[kBatch];
    void *pointers[kBatch];
    dds_sample_info_t infos[kBatch];
    for (int i = 0; i < kBatch; ++i) pointers[i] = &samples[i];
    dds_return_t n;
    while ((n = dds_take(clock->entity, pointers, infos, kBatch, kBatch)) > 0) {
      for (dds_return_t i = 0; i < n; ++i) {
        if (infos[i].valid_data && samples[i].vehicle_id == node->vehicle_id &&
            samples[i].end_of_run && samples[i].tick >= 0) {
          end_tick = samples[i].tick;
        }
      }
    }
  }
  dds_delete(waitset);
  return end_tick;
}

static bool all_seen(struct tick_record *r, int64_t end_tick) {
  pthread_mutex_lock(&r->lock);
  bool all = r->capacity >= end_tick;
  for (int64_t t = 0; all && t < end_tick; ++t) all = r->seen[t] != 0;
  pthread_mutex_unlock(&r->lock);
  return all;
}

/* The summary as JSON. Ticks expected: 0 .. end_tick - 1 (tick end_tick only carries the end
 * marker); without an end of run, first .. last of what came. */
static bool write_summary(const char *path, const char *name, struct tick_record *r,
                          int64_t end_tick) {
  pthread_mutex_lock(&r->lock);
  int64_t from = 0, to = end_tick; /* [from, to) */
  if (end_tick < 0) {
    from = r->first < 0 ? 0 : r->first;
    to = r->last + 1;
  }
  uint64_t missing = 0, distinct = 0;
  for (int64_t t = 0; t < r->capacity; ++t) distinct += r->seen[t] ? 1 : 0;
  FILE *f = fopen(path, "w");
  if (f == NULL) {
    pthread_mutex_unlock(&r->lock);
    uav_log("cannot write %s: %s", path, strerror(errno));
    return false;
  }
  fprintf(f, "{\n  \"service\": \"%s\",\n  \"executable\": \"%s\",\n", name, uav_program);
  fprintf(f, "  \"vehicle_id\": %u,\n  \"end_of_run_tick\": %lld,\n", r->vehicle_id,
          (long long)end_tick);
  fprintf(f, "  \"first_tick\": %lld,\n  \"last_tick\": %lld,\n", (long long)r->first,
          (long long)r->last);
  fprintf(f, "  \"count\": %llu,\n  \"distinct\": %llu,\n  \"duplicates\": %llu,\n",
          (unsigned long long)r->count, (unsigned long long)distinct,
          (unsigned long long)r->duplicates);
  fprintf(f, "  \"refused\": %llu,\n  \"expected\": %lld,\n", (unsigned long long)r->refused,
          (long long)(to > from ? to - from : 0));
  fprintf(f, "  \"missing\": [");
  for (int64_t t = from; t < to; ++t) {
    if (t < r->capacity && r->seen[t]) continue;
    if (missing < kMaxListedMissing) fprintf(f, "%s%lld", missing > 0 ? ", " : "", (long long)t);
    ++missing;
  }
  fprintf(f, "],\n  \"missing_count\": %llu,\n  \"missing_listed\": %llu\n}\n",
          (unsigned long long)missing,
          (unsigned long long)(missing < kMaxListedMissing ? missing : kMaxListedMissing));
  const bool ok = fclose(f) == 0;
  uav_log(
      "vehicle %u: %llu vehicle/state samples, ticks %lld..%lld, %llu missing of %lld "
      "expected -> %s",
      r->vehicle_id, (unsigned long long)r->count, (long long)r->first, (long long)r->last,
      (unsigned long long)missing, (long long)(to > from ? to - from : 0), path);
  pthread_mutex_unlock(&r->lock);
  return ok;
}

int main(int argc, char **argv) {
  uav_set_program(argv[0]);
  int domain = 0;
  const char *out = ".";
  const char *name = "observer/cyclone";
  const char *wait_roles = "dynamics";
  uint32_t vehicle_id = 1;
  double ready_timeout_s = 60.0;
  long v = 0;
  const char *env_domain = getenv("UAV_DOMAIN");
  if (env_domain != NULL) {
    if (!parse_long(env_domain, 0, 232, &v)) {
      uav_log("UAV_DOMAIN=%s is not a domain id in [0, 232]", env_domain);
      return 2;
    }
    domain = (int)v;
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
    static const char *const options[] = {"--domain",     "--out",           "--vehicle-id", "--name",
                                          "--wait-roles", "--ready-timeout", "--run-id"};
    bool known = false;
    for (size_t k = 0; k < sizeof options / sizeof options[0]; ++k) {
      known = known || strcmp(a, options[k]) == 0;
    }
    if (!known) {
      uav_log("unknown option %s", a);
      usage(stderr);
      return 2;
    }
    if (i + 1 >= argc) {
      uav_log("%s needs a value", a);
      usage(stderr);
      return 2;
    }
    const char *value = argv[++i];
    if (strcmp(a, "--domain") == 0) {
      if (!parse_long(value, 0, 232, &v)) {
        uav_log("--domain %s is not a domain id in [0, 232]", value);
        return 2;
      }
      domain = (int)v;
    } else if (strcmp(a, "--out") == 0) {
      out = value;
    } else if (strcmp(a, "--vehicle-id") == 0) {
      if (!parse_long(value, 0, 1000000000L, &v)) {
        uav_log("--vehicle-id %s is not an integer in [0, 1e9] (run.vehicle_id)", value);
        return 2;
      }
      vehicle_id = (uint32_t)v;
    } else if (strcmp(a, "--run-id") == 0) {
      if (!uav_set_run_id(value)) {
        uav_log("--run-id %s: at most 64 letters, digits, '-', '_' or '.'", value);
        return 2;
      }
    } else if (strcmp(a, "--name") == 0) {
      if (strncmp(value, "observer", 8) != 0 || strlen(value) > 32) {
        uav_log(
            "--name %s: an observer's name starts with \"observer\" and has at most 32 "
            "characters",
            value);
        return 2;
      }
      name = value;
    } else if (strcmp(a, "--wait-roles") == 0) {
      wait_roles = value;
    } else {
      char *end = NULL;
      ready_timeout_s = strtod(value, &end);
      if (end == value || *end != '\0' || !(ready_timeout_s > 0.0 && ready_timeout_s <= 3600.0)) {
        uav_log("--ready-timeout %s is not a number of seconds in (0, 3600]", value);
        return 2;
      }
    }
  }
  char roles[16][33];
  int n_roles = 0;
  {
    char list[512];
    uav_copy_string(list, sizeof list, wait_roles);
    char *save = NULL;
    for (char *role = strtok_r(list, ",", &save); role != NULL; role = strtok_r(NULL, ",", &save)) {
      if (role[0] == '\0') continue;
      if (n_roles == 16 || strlen(role) > 32) {
        uav_log("--wait-roles %s: at most 16 roles of at most 32 characters", wait_roles);
        return 2;
      }
      uav_copy_string(roles[n_roles++], sizeof roles[0], role);
    }
  }
  char path[4096];
  struct stat st;
  if (stat(out, &st) == 0 && S_ISDIR(st.st_mode)) {
    char file_name[64];
    uav_copy_string(file_name, sizeof file_name, name);
    for (char *c = file_name; *c != '\0'; ++c) {
      if (*c == '/') *c = '_';
    }
    const size_t length = strlen(out);
    const bool slash = length > 0 && out[length - 1] == '/';
    snprintf(path, sizeof path, "%s%s%s.json", out, slash ? "" : "/", file_name);
  } else {
    uav_copy_string(path, sizeof path, out);
  }

  uav_install_signal_handlers();
  uav_install_cyclone_log();
  struct tick_record record;
  memset(&record, 0, sizeof record);
  pthread_mutex_init(&record.lock, NULL);
  record.vehicle_id = vehicle_id;
  record.first = record.last = -1;
  record.last_refusal_log_s = -1e9;

  /* The observer's readers are "control" in both time modes: the mode does not matter here. */
  struct uav_node node;
  if (!uav_node_init(&node, domain, name, vehicle_id, false)) return 1;
  dds_listener_t *listener = dds_create_listener(&record);
  dds_lset_data_available(listener, on_vehicle_state);
  struct uav_port *clock = uav_node_port(&node, "sim/clock", &uav_msg_SimClock_desc,
                                         UAV_TYPE_HASH_SimClock, false, NULL);
  struct uav_port *state = uav_node_port(&node, "vehicle/state", &uav_msg_VehicleState_desc,
                                         UAV_TYPE_HASH_VehicleState, false, listener);
  dds_delete_listener(listener);
  /* Every observer answers on sim/ack/observer, naming itself (docs/ARCHITECTURE.md). */
  struct uav_port *ack = uav_node_port(&node, "sim/ack/observer", &uav_msg_LockstepAck_desc,
                                       UAV_TYPE_HASH_LockstepAck, true, NULL);
  uav_log("%s on DDS domain %d, vehicle %u: waiting for %s", name, domain, vehicle_id, wait_roles);
  if (clock == NULL || state == NULL || ack == NULL || !uav_node_hello(&node, false) ||
      !uav_node_ready(&node, (const char(*)[33])roles, n_roles, 0, ready_timeout_s, ack)) {
    uav_node_abort(&node);
    return 1;
  }
  uav_log("ready");
  const int64_t end_tick = wait_end_of_run(&node, clock);
  if (end_tick >= 0) {
    const double until_s = uav_now_s() + k_tail_timeout_s;
    while (!all_seen(&record, end_tick) && uav_now_s() < until_s) {
      const struct timespec pause = {0, 10 * 1000 * 1000};
      nanosleep(&pause, NULL);
    }
  } else {
    uav_log("no end of run (stopped or failed): the summary covers what came");
  }
  /* No more deliveries into the record once the participant is gone. */
  const bool ended = end_tick >= 0;
  if (ended) {
    uav_node_finish(&node, k_flush_timeout_s);
  } else {
    uav_node_abort(&node);
  }
  const bool written = write_summary(path, name, &record, end_tick);
  free(record.seen);
  return ended && written ? 0 : 1;
}
