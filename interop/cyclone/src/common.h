/* What every Cyclone program of interop/cyclone shares: its name for messages, stop signals,
 * a monotonic clock, and the QoS profiles of deploy/qos/profiles.xml rebuilt with Cyclone's C API
 * (only the policies that decide matching and delivery; Fast DDS tuning such as heartbeat periods
 * has no Cyclone counterpart that matters here). */
#ifndef UAV_CYCLONE_COMMON_H
#define UAV_CYCLONE_COMMON_H

#include <stdbool.h>
#include <stdint.h>

#include "dds/dds.h"

/* The program's basename (argv[0]): the prefix of every message and ServiceHello.executable. */
extern const char *uav_program;
/* The DDS partition of the run ("uav/RUN_ID", from --run-id), or "" for the default partition. */
extern char uav_partition[96];
/* Sets uav_partition from a run id; false if it is too long or has a character other than
 * letters, digits, '-', '_' and '.'. */
bool uav_set_run_id(const char *run_id);
void uav_set_program(const char *argv0);

/* printf-style message on stderr, prefixed "PROGRAM: ". */
void uav_log(const char *format, ...) __attribute__((format(printf, 1, 2)));

/* Routes Cyclone DDS's own log (warnings, errors: e.g. a sample that does not deserialize) to
 * stderr with the program's prefix. */
void uav_install_cyclone_log(void);

/* SIGINT / SIGTERM set a flag that every wait loop checks (within 50 ms). */
void uav_install_signal_handlers(void);
bool uav_stop_requested(void);

/* Monotonic time [s]. */
double uav_now_s(void);

/* The QoS profiles (deploy/qos/profiles.xml), by name:
 *   control   RELIABLE, VOLATILE; writer KEEP_ALL, reader KEEP_LAST 64
 *   watched   control + deadline 100 ms + MANUAL_BY_TOPIC liveliness, lease 500 ms
 *   latched   RELIABLE, TRANSIENT_LOCAL, KEEP_LAST 1
 *   handshake RELIABLE, TRANSIENT_LOCAL; writer KEEP_LAST 1000, reader KEEP_LAST 64
 *   lifecycle RELIABLE, TRANSIENT_LOCAL; writer KEEP_LAST 2, reader KEEP_LAST 8 (sim/hello)
 * every one with XCDR1 as the only data representation (all our structs are @final).
 * Returns NULL for an unknown profile name. The caller deletes the QoS (dds_delete_qos). */
dds_qos_t *uav_qos(const char *profile, bool writer);

/* The profile of `topic` in a lockstep or realtime run (the topic table: the data path the
 * failsafe watches is "watched" in realtime runs). NULL for a topic this code does not know. */
const char *uav_topic_profile(const char *topic, bool realtime);
/* The IDL type of `topic` ("uav::msg::NAME") and its type hash in the IDL this program was built
 * from (type_hashes.h); NULL for a topic this code does not know. */
const char *uav_topic_type(const char *topic);
const char *uav_topic_hash(const char *topic);
/* Latched topics are handed to late joiners and are not part of readiness. */
bool uav_topic_latched(const char *topic);

/* Copies `text` into a bounded IDL string (char[size]), truncating; always terminated. */
void uav_copy_string(char *dst, size_t size, const char *text);

#endif
