#include "common.h"

#include <pthread.h>
#include <signal.h>
#include <stdarg.h>
#include <ctype.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "type_hashes.h"

const char *uav_program = "uav_cyclone";
char uav_partition[96] = "";

bool uav_set_run_id(const char *run_id) {
  const size_t n = strlen(run_id);
  if (n == 0 || n > 64) return false;
  for (size_t i = 0; i < n; ++i) {
    const char c = run_id[i];
    if (!(isalnum((unsigned char)c) || c == '-' || c == '_' || c == '.')) return false;
  }
  snprintf(uav_partition, sizeof uav_partition, "uav/%s", run_id);
  return true;
}

void uav_set_program(const char *argv0) {
  const char *slash = strrchr(argv0, '/');
  uav_program = slash != NULL ? slash + 1 : argv0;
}

void uav_log(const char *format, ...) {
  char line[2048];
  va_list args;
  va_start(args, format);
  vsnprintf(line, sizeof line, format, args);
  va_end(args);
  /* One fprintf per message, so lines of two threads (listeners) never interleave. */
  fprintf(stderr, "%s: %s\n", uav_program, line);
}

/* Cyclone's own warnings and errors (a sample that does not deserialize, with its topic and type;
 * a malformed discovery message) as one line each with this program's prefix, so a log says who
 * is complaining. At most kLogLinesPerSecond a second: a peer sending garbage cannot flood it. */
enum { kLogLinesPerSecond = 5 };
static pthread_mutex_t g_log_lock = PTHREAD_MUTEX_INITIALIZER;
static double g_log_window_s = -1.0;
static unsigned g_log_lines = 0;
static unsigned long long g_log_suppressed = 0;

static void on_cyclone_log(void *arg, const dds_log_data_t *data) {
  (void)arg;
  const char *text = data->message + data->hdrsize;
  size_t size = data->size > data->hdrsize ? data->size - data->hdrsize : 0;
  while (size > 0 && (text[size - 1] == '\n' || text[size - 1] == '\r')) --size;
  while (size > 0 && (text[0] == ':' || text[0] == ' ')) {
    ++text;
    --size;
  }
  const char *level = (data->priority & (DDS_LC_FATAL | DDS_LC_ERROR)) != 0 ? "error"
                      : (data->priority & DDS_LC_WARNING) != 0              ? "warning"
                                                                            : "info";
  pthread_mutex_lock(&g_log_lock);
  const double now_s = uav_now_s();
  if (now_s - g_log_window_s >= 1.0) {
    if (g_log_suppressed > 0) {
      fprintf(stderr, "%s: cyclone dds: %llu more message(s) suppressed\n", uav_program,
              g_log_suppressed);
    }
    g_log_window_s = now_s;
    g_log_lines = 0;
    g_log_suppressed = 0;
  }
  if (g_log_lines < kLogLinesPerSecond) {
    ++g_log_lines;
    fprintf(stderr, "%s: cyclone dds %s: %.*s\n", uav_program, level, (int)size, text);
  } else {
    ++g_log_suppressed;
  }
  pthread_mutex_unlock(&g_log_lock);
}

void uav_install_cyclone_log(void) { dds_set_log_sink(on_cyclone_log, NULL); }

static volatile sig_atomic_t g_stop = 0;

static void on_signal(int signal_number) {
  (void)signal_number;
  g_stop = 1;
}

void uav_install_signal_handlers(void) {
  struct sigaction action;
  memset(&action, 0, sizeof action);
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, NULL);
  sigaction(SIGTERM, &action, NULL);
}

bool uav_stop_requested(void) { return g_stop != 0; }

double uav_now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

dds_qos_t *uav_qos(const char *profile, bool writer) {
  dds_qos_t *qos = dds_create_qos();
  /* Writers of the data path block at most this long on a full history before write fails, as
   * Fast DDS's max_blocking_time of 5 s in the profiles. */
  const dds_duration_t max_blocking = DDS_SECS(5);
  dds_qset_data_representation(qos, 1,
                               (dds_data_representation_id_t[]){DDS_DATA_REPRESENTATION_XCDR1});
  /* The run's partition: two runs on one domain never see each other. */
  if (uav_partition[0] != '\0') dds_qset_partition1(qos, uav_partition);
  if (strcmp(profile, "control") == 0 || strcmp(profile, "watched") == 0) {
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, max_blocking);
    dds_qset_durability(qos, DDS_DURABILITY_VOLATILE);
    if (writer) {
      dds_qset_history(qos, DDS_HISTORY_KEEP_ALL, 0);
    } else {
      dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 64);
    }
    if (strcmp(profile, "watched") == 0) {
      dds_qset_deadline(qos, DDS_MSECS(100));
      /* MANUAL_BY_TOPIC: every write asserts liveliness, so a hung loop is seen, not only a
       * dead process. */
      dds_qset_liveliness(qos, DDS_LIVELINESS_MANUAL_BY_TOPIC, DDS_MSECS(500));
    }
  } else if (strcmp(profile, "latched") == 0) {
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, max_blocking);
    dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  } else if (strcmp(profile, "handshake") == 0) {
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, max_blocking);
    dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, writer ? 1000 : 64);
  } else if (strcmp(profile, "lifecycle") == 0) {
    dds_qset_reliability(qos, DDS_RELIABILITY_RELIABLE, max_blocking);
    dds_qset_durability(qos, DDS_DURABILITY_TRANSIENT_LOCAL);
    /* Per instance (one per service): its hello and its done hello. */
    dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, writer ? 2 : 8);
  } else {
    dds_delete_qos(qos);
    return NULL;
  }
  return qos;
}

struct topic_row {
  const char *name;
  const char *type;
  const char *hash; /* of the IDL this program was built from */
  const char *lockstep;
  const char *realtime;
  bool latched;
};

#define UAV_TYPE(NAME) "uav::msg::" #NAME, UAV_TYPE_HASH_##NAME

/* The topic table (common/src/topic_table.cpp): name, type, QoS profile per time mode. */
static const struct topic_row k_topics[] = {
    {"sim/clock", UAV_TYPE(SimClock), "control", "control", false},
    {"vehicle/state", UAV_TYPE(VehicleState), "control", "control", false},
    {"sim/events", UAV_TYPE(SimEvent), "control", "control", false},
    /* One ack topic per role (a role answers only as itself), one for every observer. */
    {"sim/ack/sensors", UAV_TYPE(LockstepAck), "handshake", "handshake", false},
    {"sim/ack/target", UAV_TYPE(LockstepAck), "handshake", "handshake", false},
    {"sim/ack/avoidance", UAV_TYPE(LockstepAck), "handshake", "handshake", false},
    {"sim/ack/controller", UAV_TYPE(LockstepAck), "handshake", "handshake", false},
    {"sim/ack/recorder", UAV_TYPE(LockstepAck), "handshake", "handshake", false},
    {"sim/ack/observer", UAV_TYPE(LockstepAck), "handshake", "handshake", false},
    {"sim/hello", UAV_TYPE(ServiceHello), "lifecycle", "lifecycle", true},
    {"world/octomap", UAV_TYPE(OctomapMsg), "latched", "latched", true},
    {"sensors/proximity", UAV_TYPE(Proximity), "control", "watched", false},
    {"target/path", UAV_TYPE(TargetPath), "latched", "latched", true},
    {"target/state", UAV_TYPE(TargetState), "control", "watched", false},
    {"avoidance/command", UAV_TYPE(AvoidanceCommand), "control", "watched", false},
    {"control/motors", UAV_TYPE(MotorCommand), "control", "watched", false},
    {"control/debug", UAV_TYPE(ControlDebug), "telemetry", "telemetry", false},
    {"control/status", UAV_TYPE(ControlStatus), "telemetry", "telemetry", false},
};

static const struct topic_row *find_topic(const char *topic) {
  for (size_t i = 0; i < sizeof k_topics / sizeof k_topics[0]; ++i) {
    if (strcmp(k_topics[i].name, topic) == 0) return &k_topics[i];
  }
  return NULL;
}

const char *uav_topic_profile(const char *topic, bool realtime) {
  const struct topic_row *row = find_topic(topic);
  if (row == NULL) return NULL;
  return realtime ? row->realtime : row->lockstep;
}

const char *uav_topic_type(const char *topic) {
  const struct topic_row *row = find_topic(topic);
  return row != NULL ? row->type : NULL;
}

const char *uav_topic_hash(const char *topic) {
  const struct topic_row *row = find_topic(topic);
  return row != NULL ? row->hash : NULL;
}

bool uav_topic_latched(const char *topic) {
  const struct topic_row *row = find_topic(topic);
  /* sim/hello and the maps are latched; an unknown topic is treated as a data-path topic. */
  return row != NULL && row->latched;
}

void uav_copy_string(char *dst, size_t size, const char *text) {
  if (size == 0) return;
  snprintf(dst, size, "%s", text);
}
