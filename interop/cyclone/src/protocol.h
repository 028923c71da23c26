/* The service protocol every program of the system follows, whatever its DDS vendor:
 *  1. create every reader and writer;
 *  2. write a ServiceHello on sim/hello (reliable, transient-local) listing every port (topic,
 *     IDL type name, type hash, writes or reads) except sim/hello itself;
 *  3. read sim/hello until every service the run names has said hello, refusing any port whose
 *     type name or hash differs from ours on the same topic;
 *  4. readiness: every writer of a non-latched topic has matched as many readers as there are
 *     services announcing they read it, every reader as many writers as services writing it;
 *     then answer tick -1 on the node's own ack topic (sim/ack/ROLE; every observer:
 *     sim/ack/observer), naming itself;
 *  5. ... the run ...;
 *  6. at the end: wait until every writer is acknowledged, write the hello again with
 *     done = true and the number of samples each writer wrote, wait for its acknowledgement,
 *     delete the participant.
 * A node is one program's side of this: its participant, ports, the hellos it has seen. */
#ifndef UAV_CYCLONE_PROTOCOL_H
#define UAV_CYCLONE_PROTOCOL_H

#include <stdbool.h>
#include <stdint.h>

#include "dds/dds.h"
#include "uav_msgs.h"

#define UAV_MAX_PORTS 8
#define UAV_MAX_PEERS 64
#define UAV_MAX_HELLO_PORTS 32 /* sequence<PortInfo, 32> */

struct uav_port {
  const char *topic;     /* e.g. "target/state" */
  const char *type_name; /* e.g. "uav::msg::TargetState" */
  const char *type_hash; /* UAV_TYPE_HASH_TargetState of the IDL this program was built from */
  bool writes;
  bool answers;        /* a writer whose sample tagged k answers tick k (no sim/ack for k) */
  bool latched;        /* transient-local topics are not part of readiness */
  dds_entity_t entity; /* the reader or writer */
  uint64_t written;    /* [-] samples written (writers) */
};

/* One service's hello as last seen. */
struct uav_peer {
  char service[33];
  char executable[65];
  bool done;
  uint32_t n_ports;
  uav_msg_PortInfo ports[UAV_MAX_HELLO_PORTS];
};

struct uav_node {
  const char *service; /* role name, or "observer..." */
  uint32_t vehicle_id;
  bool realtime;
  dds_entity_t participant;
  dds_entity_t hello_writer;
  dds_entity_t hello_reader;
  dds_listener_t *qos_listener; /* logs incompatible QoS on every port */
  int n_ports;
  struct uav_port ports[UAV_MAX_PORTS];
  int n_peers;
  struct uav_peer peers[UAV_MAX_PEERS]; /* peers[0] is this node itself */
  uint64_t refused_hellos;
};

/* Joins `domain` and creates the sim/hello writer and reader. Logs and returns false on failure. */
bool uav_node_init(struct uav_node *node, int domain, const char *service, uint32_t vehicle_id,
                   bool realtime);

/* Creates a writer or reader on `topic`, its QoS from the topic table for this run's mode.
 * `listener` (may be NULL) is merged with the node's incompatible-QoS logging. Returns the port,
 * or NULL after logging why. */
struct uav_port *uav_node_port(struct uav_node *node, const char *topic,
                               const dds_topic_descriptor_t *descriptor, const char *type_hash,
                               bool writes, dds_listener_t *listener);

/* dds_write, counted; logs and returns false on failure. */
bool uav_node_write(struct uav_node *node, struct uav_port *port, const void *sample);

/* Writes this node's hello (done = false), or the done hello with the counts of every writer. */
bool uav_node_hello(struct uav_node *node, bool done);

/* Takes every new hello of this vehicle. Returns false (after logging both sides) when one
 * announces a port with the same topic as ours but another type name or type hash. */
bool uav_node_poll_hellos(struct uav_node *node);

/* Steps 3 and 4: waits until every role of `roles` (n_roles of them) and `observers` distinct
 * services named observer... have said hello and every port is matched, then answers tick -1
 * on `ack`. Returns false after logging what is missing (timeout, stop signal, type mismatch). */
bool uav_node_ready(struct uav_node *node, const char (*roles)[33], int n_roles, uint32_t observers,
                    double timeout_s, struct uav_port *ack);

/* Writes LockstepAck {vehicle_id, service, tick} on `ack` (the node's own ack topic). */
bool uav_node_ack(struct uav_node *node, struct uav_port *ack, int64_t tick);

/* Step 6: flushes every writer (at most timeout_s each), writes and flushes the done hello,
 * deletes the participant. */
void uav_node_finish(struct uav_node *node, double timeout_s);

/* Deletes the participant without the done hello (after a failure). */
void uav_node_abort(struct uav_node *node);

#endif
