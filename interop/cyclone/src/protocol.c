#include "protocol.h"

#include <stdio.h>
#include <string.h>
#include <time.h>

#include "common.h"

static const char *k_hello_topic = "sim/hello";

static void on_requested_incompatible_qos(dds_entity_t reader,
                                          const dds_requested_incompatible_qos_status_t status,
                                          void *arg) {
  (void)reader;
  /* A silent non-match would only show as a readiness timeout: say which policy. */
  uav_log("%s: a writer offers incompatible QoS (policy id %u, %u so far)", (const char *)arg,
          status.last_policy_id, status.total_count);
}

static void on_offered_incompatible_qos(dds_entity_t writer,
                                        const dds_offered_incompatible_qos_status_t status,
                                        void *arg) {
  (void)writer;
  uav_log("%s: a reader requests incompatible QoS (policy id %u, %u so far)", (const char *)arg,
          status.last_policy_id, status.total_count);
}

/* The listener of a port: the caller's callbacks plus the incompatible-QoS log. */
static dds_listener_t *port_listener(dds_listener_t *base, const char *topic) {
  dds_listener_t *l = dds_create_listener(NULL);
  if (base != NULL) dds_copy_listener(l, base);
  dds_lset_requested_incompatible_qos_arg(l, on_requested_incompatible_qos, (void *)topic, false);
  dds_lset_offered_incompatible_qos_arg(l, on_offered_incompatible_qos, (void *)topic, false);
  return l;
}

static dds_entity_t create_endpoint(struct uav_node *node, const char *topic,
                                    const dds_topic_descriptor_t *descriptor, bool writes,
                                    dds_listener_t *listener) {
  const char *profile = uav_topic_profile(topic, node->realtime);
  if (profile == NULL) {
    uav_log("%s: not a topic of the topic table", topic);
    return -1;
  }
  const dds_entity_t t = dds_create_topic(node->participant, descriptor, topic, NULL, NULL);
  if (t < 0) {
    uav_log("cannot create topic %s (%s): %s", topic, descriptor->m_typename, dds_strretcode(t));
    return t;
  }
  dds_qos_t *qos = uav_qos(profile, writes);
  dds_listener_t *l = port_listener(listener, topic);
  const dds_entity_t e = writes ? dds_create_writer(node->participant, t, qos, l)
                                : dds_create_reader(node->participant, t, qos, l);
  dds_delete_listener(l);
  dds_delete_qos(qos);
  if (e < 0) {
    uav_log("cannot create a %s on %s with QoS profile '%s': %s", writes ? "writer" : "reader",
            topic, profile, dds_strretcode(e));
  }
  return e;
}

bool uav_node_init(struct uav_node *node, int domain, const char *service, uint32_t vehicle_id,
                   bool realtime) {
  memset(node, 0, sizeof *node);
  node->service = service;
  node->vehicle_id = vehicle_id;
  node->realtime = realtime;
  node->participant = dds_create_participant((dds_domainid_t)domain, NULL, NULL);
  if (node->participant < 0) {
    uav_log("cannot join DDS domain %d: %s", domain, dds_strretcode(node->participant));
    return false;
  }
  node->hello_writer = create_endpoint(node, k_hello_topic, &uav_msg_ServiceHello_desc, true, NULL);
  node->hello_reader =
      create_endpoint(node, k_hello_topic, &uav_msg_ServiceHello_desc, false, NULL);
  if (node->hello_writer < 0 || node->hello_reader < 0) {
    dds_delete(node->participant);
    return false;
  }
  /* peers[0] is this node: its hello counts in the topology like any other. */
  node->n_peers = 1;
  uav_copy_string(node->peers[0].service, sizeof node->peers[0].service, service);
  uav_copy_string(node->peers[0].executable, sizeof node->peers[0].executable, uav_program);
  return true;
}

struct uav_port *uav_node_port(struct uav_node *node, const char *topic,
                               const dds_topic_descriptor_t *descriptor, const char *type_hash,
                               bool writes, dds_listener_t *listener) {
  if (node->n_ports >= UAV_MAX_PORTS) {
    uav_log("too many ports (at most %d)", UAV_MAX_PORTS);
    return NULL;
  }
  const dds_entity_t e = create_endpoint(node, topic, descriptor, writes, listener);
  if (e < 0) return NULL;
  struct uav_port *p = &node->ports[node->n_ports++];
  p->topic = topic;
  p->type_name = descriptor->m_typename;
  p->type_hash = type_hash;
  p->writes = writes;
  p->latched = uav_topic_latched(topic);
  p->entity = e;
  p->written = 0;
  return p;
}

bool uav_node_write(struct uav_node *node, struct uav_port *port, const void *sample) {
  (void)node;
  const dds_return_t rc = dds_write(port->entity, sample);
  if (rc != DDS_RETCODE_OK) {
    uav_log("write on %s failed: %s", port->topic, dds_strretcode(rc));
    return false;
  }
  ++port->written;
  return true;
}

static void fill_port_info(uav_msg_PortInfo *info, const struct uav_port *p) {
  memset(info, 0, sizeof *info);
  uav_copy_string(info->topic, sizeof info->topic, p->topic);
  uav_copy_string(info->type_name, sizeof info->type_name, p->type_name);
  uav_copy_string(info->type_hash, sizeof info->type_hash, p->type_hash);
  info->writes = p->writes;
  info->answers = p->answers;
}

bool uav_node_hello(struct uav_node *node, bool done) {
  uav_msg_PortInfo ports[UAV_MAX_PORTS];
  uav_msg_TopicCount counts[UAV_MAX_PORTS];
  uint32_t n_counts = 0;
  for (int i = 0; i < node->n_ports; ++i) {
    fill_port_info(&ports[i], &node->ports[i]);
    if (node->ports[i].writes) {
      memset(&counts[n_counts], 0, sizeof counts[n_counts]);
      uav_copy_string(counts[n_counts].topic, sizeof counts[n_counts].topic, node->ports[i].topic);
      counts[n_counts].samples = node->ports[i].written;
      ++n_counts;
    }
  }
  struct uav_peer *self = &node->peers[0];
  self->n_ports = (uint32_t)node->n_ports;
  memcpy(self->ports, ports, sizeof ports[0] * (size_t)node->n_ports);
  self->done = done;

  uav_msg_ServiceHello hello;
  memset(&hello, 0, sizeof hello);
  hello.vehicle_id = node->vehicle_id;
  uav_copy_string(hello.service, sizeof hello.service, node->service);
  uav_copy_string(hello.executable, sizeof hello.executable, uav_program);
  hello.done = done;
  hello.ports._buffer = ports;
  hello.ports._length = hello.ports._maximum = (uint32_t)node->n_ports;
  hello.ports._release = false;
  if (done) {
    hello.counts._buffer = counts;
    hello.counts._length = hello.counts._maximum = n_counts;
  }
  hello.counts._release = false;
  const dds_return_t rc = dds_write(node->hello_writer, &hello);
  if (rc != DDS_RETCODE_OK) {
    uav_log("write on %s failed: %s", k_hello_topic, dds_strretcode(rc));
    return false;
  }
  return true;
}

static struct uav_peer *peer_of(struct uav_node *node, const char *service) {
  for (int i = 0; i < node->n_peers; ++i) {
    if (strcmp(node->peers[i].service, service) == 0) return &node->peers[i];
  }
  if (node->n_peers >= UAV_MAX_PEERS) return NULL;
  struct uav_peer *p = &node->peers[node->n_peers++];
  memset(p, 0, sizeof *p);
  uav_copy_string(p->service, sizeof p->service, service);
  return p;
}

/* One announced port against this build's topic table: the same topic must have the same type
 * name and type hash, whether or not this program uses the topic (a mismatch anywhere means two
 * builds of different IDLs in one run). A topic this build does not know is not ours to judge. */
static bool check_types(const struct uav_node *node, const uav_msg_ServiceHello *hello,
                        const uav_msg_PortInfo *theirs) {
  const char *type = uav_topic_type(theirs->topic);
  const char *hash = uav_topic_hash(theirs->topic);
  if (type == NULL ||
      (strcmp(type, theirs->type_name) == 0 && strcmp(hash, theirs->type_hash) == 0)) {
    return true;
  }
  uav_log(
      "%s: type mismatch on %s: service %s (%s) %s it as %s with IDL hash %s, but this "
      "program (%s) has %s with IDL hash %s: the two were built from different versions of "
      "idl/uav_msgs.idl",
      node->service, theirs->topic, hello->service, hello->executable,
      theirs->writes ? "writes" : "reads", theirs->type_name, theirs->type_hash, uav_program, type,
      hash);
  return false;
}

bool uav_node_poll_hellos(struct uav_node *node) {
  enum { kBatch = 16 };
  bool ok = true;
  for (;;) {
    void *samples[kBatch] = {NULL};
    dds_sample_info_t infos[kBatch];
    const dds_return_t n = dds_take(node->hello_reader, samples, infos, kBatch, kBatch);
    if (n <= 0) break;
    for (dds_return_t i = 0; i < n; ++i) {
      if (!infos[i].valid_data) continue;
      const uav_msg_ServiceHello *h = samples[i];
      if (h->vehicle_id != node->vehicle_id) continue;
      if (h->service[0] == '\0') {
        if (node->refused_hellos++ == 0) uav_log("refused a hello on sim/hello: no service name");
        continue;
      }
      /* Our own hello comes back through our reader; peers[0] has it already. */
      if (strcmp(h->service, node->service) == 0) continue;
      struct uav_peer *peer = peer_of(node, h->service);
      if (peer == NULL) {
        uav_log("more than %d services on sim/hello; ignoring %s", UAV_MAX_PEERS, h->service);
        continue;
      }
      uav_copy_string(peer->executable, sizeof peer->executable, h->executable);
      /* A hello's ports make the topology (a restarted service's new hello replaces them);
       * a done hello only says the service has finished. */
      if (!h->done || peer->n_ports == 0) {
        uint32_t n_ports = h->ports._length;
        if (n_ports > UAV_MAX_HELLO_PORTS) n_ports = UAV_MAX_HELLO_PORTS;
        peer->n_ports = n_ports;
        if (n_ports > 0) memcpy(peer->ports, h->ports._buffer, sizeof peer->ports[0] * n_ports);
      }
      peer->done = peer->done || h->done;
      for (uint32_t k = 0; k < h->ports._length; ++k) {
        if (!check_types(node, h, &h->ports._buffer[k])) ok = false;
      }
    }
    dds_return_loan(node->hello_reader, samples, n);
  }
  return ok;
}

/* How many services announce `topic` on the other side of `port`; their names in `names`. */
static int expected_peers(const struct uav_node *node, const struct uav_port *port, char *names,
                          size_t size) {
  int n = 0;
  if (size > 0) names[0] = '\0';
  for (int i = 0; i < node->n_peers; ++i) {
    const struct uav_peer *peer = &node->peers[i];
    if (peer->done) continue; /* a service that has finished matches nobody any more */
    for (uint32_t k = 0; k < peer->n_ports; ++k) {
      if (strcmp(peer->ports[k].topic, port->topic) == 0 && peer->ports[k].writes != port->writes) {
        if (n > 0) strncat(names, ", ", size - strlen(names) - 1);
        strncat(names, peer->service, size - strlen(names) - 1);
        ++n;
        break;
      }
    }
  }
  return n;
}

static int matched_count(const struct uav_port *port) {
  if (port->writes) {
    dds_publication_matched_status_t s;
    if (dds_get_publication_matched_status(port->entity, &s) != DDS_RETCODE_OK) return 0;
    return (int)s.current_count;
  }
  dds_subscription_matched_status_t s;
  if (dds_get_subscription_matched_status(port->entity, &s) != DDS_RETCODE_OK) return 0;
  return (int)s.current_count;
}

static bool has_peer(const struct uav_node *node, const char *service) {
  for (int i = 0; i < node->n_peers; ++i) {
    if (strcmp(node->peers[i].service, service) == 0) return true;
  }
  return false;
}

static uint32_t observer_count(const struct uav_node *node) {
  uint32_t n = 0;
  for (int i = 0; i < node->n_peers; ++i) {
    if (strncmp(node->peers[i].service, "observer", 8) == 0) ++n;
  }
  return n;
}

/* True when every hello is in and every port matched; else `why` says what is missing. */
static bool ready_now(const struct uav_node *node, const char (*roles)[33], int n_roles,
                      uint32_t observers, char *why, size_t size) {
  bool ready = true;
  why[0] = '\0';
  char missing[512] = "";
  for (int i = 0; i < n_roles; ++i) {
    if (!has_peer(node, roles[i])) {
      if (missing[0] != '\0') strncat(missing, ", ", sizeof missing - strlen(missing) - 1);
      strncat(missing, roles[i], sizeof missing - strlen(missing) - 1);
    }
  }
  if (missing[0] != '\0') {
    ready = false;
    snprintf(why + strlen(why), size - strlen(why), " no hello from %s;", missing);
  }
  const uint32_t seen = observer_count(node);
  if (seen < observers) {
    ready = false;
    snprintf(why + strlen(why), size - strlen(why), " hellos from %u of %u observers;", seen,
             observers);
  }
  for (int i = 0; i < node->n_ports; ++i) {
    const struct uav_port *p = &node->ports[i];
    if (p->latched) continue;
    char names[512];
    const int expected = expected_peers(node, p, names, sizeof names);
    const int matched = matched_count(p);
    if (matched < expected) {
      ready = false;
      snprintf(why + strlen(why), size - strlen(why), " %s %s matched %d of %d %s (%s);", p->topic,
               p->writes ? "writer" : "reader", matched, expected,
               p->writes ? "readers" : "writers", names);
    }
  }
  return ready;
}

static void sleep_s(double s) {
  struct timespec t;
  t.tv_sec = (time_t)s;
  t.tv_nsec = (long)((s - (double)t.tv_sec) * 1e9);
  nanosleep(&t, NULL);
}

bool uav_node_ready(struct uav_node *node, const char (*roles)[33], int n_roles, uint32_t observers,
                    double timeout_s, struct uav_port *ack) {
  const double deadline = uav_now_s() + timeout_s;
  char why[4096];
  for (;;) {
    if (uav_stop_requested()) {
      uav_log("%s: stopped before the run started", node->service);
      return false;
    }
    if (!uav_node_poll_hellos(node)) return false;
    if (ready_now(node, roles, n_roles, observers, why, sizeof why)) break;
    if (uav_now_s() >= deadline) {
      uav_log("%s: not ready after %g s:%s", node->service, timeout_s, why);
      return false;
    }
    /* Matches change without a sample to wake on: poll, briefly. */
    sleep_s(0.01);
  }
  return uav_node_ack(node, ack, -1);
}

bool uav_node_ack(struct uav_node *node, struct uav_port *ack, int64_t tick) {
  uav_msg_LockstepAck a;
  memset(&a, 0, sizeof a);
  a.vehicle_id = node->vehicle_id;
  uav_copy_string(a.service, sizeof a.service, node->service);
  a.tick = tick;
  return uav_node_write(node, ack, &a);
}

void uav_node_finish(struct uav_node *node, double timeout_s) {
  for (int i = 0; i < node->n_ports; ++i) {
    const struct uav_port *p = &node->ports[i];
    if (!p->writes) continue;
    const dds_return_t rc = dds_wait_for_acks(p->entity, (dds_duration_t)(timeout_s * 1e9));
    if (rc != DDS_RETCODE_OK) {
      uav_log("%s: not every reader acknowledged within %g s (%s)", p->topic, timeout_s,
              dds_strretcode(rc));
    }
  }
  if (uav_node_hello(node, true)) {
    const dds_return_t rc =
        dds_wait_for_acks(node->hello_writer, (dds_duration_t)(timeout_s * 1e9));
    if (rc != DDS_RETCODE_OK) {
      uav_log("sim/hello: the done hello was not acknowledged within %g s (%s)", timeout_s,
              dds_strretcode(rc));
    }
  }
  dds_delete(node->participant);
  node->participant = 0;
}

void uav_node_abort(struct uav_node *node) {
  if (node->participant > 0) dds_delete(node->participant);
  node->participant = 0;
}
