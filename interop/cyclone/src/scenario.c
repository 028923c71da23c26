#include "scenario.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <yaml.h>

#include "common.h"

/* The loader's pi (common/include/uav/math.hpp): the range of target.heading. */
static const double k_pi = 3.14159265358979323846;

/* Every role a scenario may name (common/src/topic_table.cpp); dynamics and controller are
 * required. */
static const char *const k_known_roles[] = {"recorder",  "sensors",    "target",
                                            "avoidance", "controller", "dynamics"};

struct reader {
  yaml_document_t doc;
  const char *file;
};

static int line_of(const yaml_node_t *node) { return (int)node->start_mark.line + 1; }

/* A refusal: "FILE:LINE: SECTION.KEY ..." as the C++ loader words it. */
static void refuse(const struct reader *r, const yaml_node_t *at, const char *format, ...)
    __attribute__((format(printf, 3, 4)));
static void refuse(const struct reader *r, const yaml_node_t *at, const char *format, ...) {
  char what[1024];
  va_list args;
  va_start(args, format);
  vsnprintf(what, sizeof what, format, args);
  va_end(args);
  if (at != NULL) {
    uav_log("%s:%d: %s", r->file, line_of(at), what);
  } else {
    uav_log("%s: %s", r->file, what);
  }
}

/* True for a node that holds nothing: an empty value, "~" or "null" (yaml-cpp's Null). */
static bool is_null(const yaml_node_t *node) {
  if (node == NULL) return true;
  if (node->type != YAML_SCALAR_NODE || node->data.scalar.style != YAML_PLAIN_SCALAR_STYLE) {
    return false;
  }
  const char *v = (const char *)node->data.scalar.value;
  return v[0] == '\0' || strcmp(v, "~") == 0 || strcmp(v, "null") == 0 || strcmp(v, "Null") == 0 ||
         strcmp(v, "NULL") == 0;
}

/* How the C++ loader names a wrong node in its messages. */
static void describe(const yaml_node_t *node, char *out, size_t size) {
  if (is_null(node)) {
    snprintf(out, size, "nothing");
  } else if (node->type == YAML_SCALAR_NODE) {
    snprintf(out, size, "'%s'", (const char *)node->data.scalar.value);
  } else if (node->type == YAML_SEQUENCE_NODE) {
    snprintf(out, size, "a list");
  } else {
    snprintf(out, size, "a map");
  }
}

/* The value of `key` in mapping `map`, or NULL (a map key is always a scalar here). */
static yaml_node_t *lookup(struct reader *r, yaml_node_t *map, const char *key,
                           yaml_node_t **key_node) {
  if (map == NULL || map->type != YAML_MAPPING_NODE) return NULL;
  for (yaml_node_pair_t *p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top; ++p) {
    yaml_node_t *k = yaml_document_get_node(&r->doc, p->key);
    if (k != NULL && k->type == YAML_SCALAR_NODE &&
        strcmp((const char *)k->data.scalar.value, key) == 0) {
      if (key_node != NULL) *key_node = k;
      return yaml_document_get_node(&r->doc, p->value);
    }
  }
  return NULL;
}

/* A section of the file: absent or empty means every default; anything but a map is refused. */
static bool section(struct reader *r, yaml_node_t *root, const char *name, yaml_node_t **out) {
  *out = lookup(r, root, name, NULL);
  if (is_null(*out)) {
    *out = NULL;
    return true;
  }
  if ((*out)->type != YAML_MAPPING_NODE) {
    char got[256];
    describe(*out, got, sizeof got);
    refuse(r, *out, "%s: expected a map of parameters, got %s", name, got);
    return false;
  }
  return true;
}

/* A number as the loader reads it (std::stod of the whole scalar, finite). */
static bool parse_number(struct reader *r, const yaml_node_t *node, const char *where,
                         double *out) {
  if (node->type != YAML_SCALAR_NODE || is_null(node)) {
    char got[256];
    describe(node, got, sizeof got);
    refuse(r, node, "%s: expected a number, got %s", where, got);
    return false;
  }
  const char *text = (const char *)node->data.scalar.value;
  char *end = NULL;
  errno = 0;
  const double v = strtod(text, &end);
  /* std::stod throws on ERANGE overflow (and on underflow to zero); both are refusals there. */
  if (end == text || *end != '\0' || errno == ERANGE) {
    refuse(r, node, "%s: expected a number, got '%s'", where, text);
    return false;
  }
  if (!isfinite(v)) {
    refuse(r, node, "%s = %s is not a finite number", where, text);
    return false;
  }
  *out = v;
  return true;
}

static bool check_range(struct reader *r, const yaml_node_t *node, const char *where, double v,
                        double min, double max, const char *unit) {
  if (v < min || v > max) {
    refuse(r, node, "%s = %.10g is out of range [%.10g, %.10g]%s%s", where, v, min, max,
           unit[0] != '\0' ? " " : "", unit);
    return false;
  }
  return true;
}

/* section.key: a number in [min, max] [unit]; absent keeps the default in *field. */
static bool number(struct reader *r, yaml_node_t *map, const char *section_name, const char *key,
                   double min, double max, const char *unit, double *field) {
  yaml_node_t *node = lookup(r, map, key, NULL);
  if (node == NULL) return true;
  char where[128];
  snprintf(where, sizeof where, "%s.%s", section_name, key);
  double v = 0.0;
  if (!parse_number(r, node, where, &v) || !check_range(r, node, where, v, min, max, unit)) {
    return false;
  }
  *field = v;
  return true;
}

static bool integer(struct reader *r, yaml_node_t *map, const char *section_name, const char *key,
                    double min, double max, uint32_t *field) {
  yaml_node_t *node = lookup(r, map, key, NULL);
  if (node == NULL) return true;
  char where[128];
  snprintf(where, sizeof where, "%s.%s", section_name, key);
  double v = 0.0;
  if (!parse_number(r, node, where, &v)) return false;
  if (v != floor(v)) {
    refuse(r, node, "%s = %s is not an integer", where, (const char *)node->data.scalar.value);
    return false;
  }
  if (!check_range(r, node, where, v, min, max, "")) return false;
  *field = (uint32_t)v;
  return true;
}

/* section.key: a list of exactly n numbers, each in [min, max]. */
static bool vector(struct reader *r, yaml_node_t *map, const char *section_name, const char *key,
                   size_t n, double min, double max, const char *unit, double *field) {
  yaml_node_t *node = lookup(r, map, key, NULL);
  if (node == NULL) return true;
  char where[128];
  snprintf(where, sizeof where, "%s.%s", section_name, key);
  size_t size = 0;
  if (node->type == YAML_SEQUENCE_NODE) {
    size = (size_t)(node->data.sequence.items.top - node->data.sequence.items.start);
  }
  if (node->type != YAML_SEQUENCE_NODE || size != n) {
    char got[256];
    describe(node, got, sizeof got);
    if (node->type == YAML_SEQUENCE_NODE) {
      refuse(r, node, "%s: expected a list of %zu numbers, got %s of %zu", where, n, got, size);
    } else {
      refuse(r, node, "%s: expected a list of %zu numbers, got %s", where, n, got);
    }
    return false;
  }
  double values[8];
  for (size_t i = 0; i < n; ++i) {
    yaml_node_t *item = yaml_document_get_node(&r->doc, node->data.sequence.items.start[i]);
    char item_where[160];
    snprintf(item_where, sizeof item_where, "%s[%zu]", where, i);
    if (!parse_number(r, item, item_where, &values[i]) ||
        !check_range(r, item, item_where, values[i], min, max, unit)) {
      return false;
    }
  }
  for (size_t i = 0; i < n; ++i) field[i] = values[i];
  return true;
}

/* section.key: one of `names` (n of them); *field = its index. */
static bool choice(struct reader *r, yaml_node_t *map, const char *section_name, const char *key,
                   const char *const *names, int n, int *field) {
  yaml_node_t *node = lookup(r, map, key, NULL);
  if (node == NULL) return true;
  if (node->type == YAML_SCALAR_NODE && !is_null(node)) {
    for (int i = 0; i < n; ++i) {
      if (strcmp((const char *)node->data.scalar.value, names[i]) == 0) {
        *field = i;
        return true;
      }
    }
  }
  char options[256] = "";
  for (int i = 0; i < n; ++i) {
    if (i > 0) strncat(options, " | ", sizeof options - strlen(options) - 1);
    strncat(options, names[i], sizeof options - strlen(options) - 1);
  }
  char got[256];
  describe(node, got, sizeof got);
  refuse(r, node, "%s.%s = %s is not one of %s", section_name, key, got, options);
  return false;
}

static bool load_run(struct reader *r, yaml_node_t *run, struct uav_scenario *s) {
  static const char *const modes[] = {"lockstep", "realtime"};
  int mode = s->realtime ? 1 : 0;
  if (!number(r, run, "run", "duration_s", 0.1, 3600.0, "s", &s->duration_s) ||
      !number(r, run, "run", "rate_hz", 10.0, 1000.0, "Hz", &s->rate_hz) ||
      !choice(r, run, "run", "mode", modes, 2, &mode) ||
      !integer(r, run, "run", "vehicle_id", 0, 1e9, &s->vehicle_id) ||
      !number(r, run, "run", "ready_timeout_s", 1.0, 600.0, "s", &s->ready_timeout_s) ||
      !integer(r, run, "run", "observers", 0, 16, &s->observers)) {
    return false;
  }
  s->realtime = mode == 1;
  return true;
}

static bool load_target(struct reader *r, yaml_node_t *target, struct uav_scenario *s) {
  static const char *const kinds[] = {"line", "sine", "planner"};
  int kind = (int)s->target_kind;
  if (!choice(r, target, "target", "type", kinds, 3, &kind) ||
      !vector(r, target, "target", "start", 2, -1e4, 1e4, "m", s->target_start_m) ||
      !number(r, target, "target", "heading", -k_pi, k_pi, "rad", &s->target_heading_rad) ||
      !number(r, target, "target", "speed", 0.0, 5.0, "m/s", &s->target_speed_mps) ||
      !number(r, target, "target", "start_delay", 0.0, 600.0, "s", &s->target_start_delay_s) ||
      !integer(r, target, "target", "seed", 0, 4294967295.0, &s->target_seed)) {
    return false;
  }
  s->target_kind = (enum uav_target_kind)kind;
  return true;
}

static bool load_services(struct reader *r, yaml_node_t *root, struct uav_scenario *s) {
  char role_list[256] = "";
  for (size_t i = 0; i < sizeof k_known_roles / sizeof k_known_roles[0]; ++i) {
    if (i > 0) strncat(role_list, ", ", sizeof role_list - strlen(role_list) - 1);
    strncat(role_list, k_known_roles[i], sizeof role_list - strlen(role_list) - 1);
  }
  yaml_node_t *services = lookup(r, root, "services", NULL);
  if (services == NULL || services->type != YAML_MAPPING_NODE) {
    refuse(r, NULL, "services: expected a map of role: executable (roles: %s)", role_list);
    return false;
  }
  for (yaml_node_pair_t *p = services->data.mapping.pairs.start;
       p < services->data.mapping.pairs.top; ++p) {
    yaml_node_t *k = yaml_document_get_node(&r->doc, p->key);
    yaml_node_t *v = yaml_document_get_node(&r->doc, p->value);
    if (k == NULL || k->type != YAML_SCALAR_NODE) {
      refuse(r, k, "services: a role must be a name");
      return false;
    }
    const char *role = (const char *)k->data.scalar.value;
    bool known = false;
    for (size_t i = 0; i < sizeof k_known_roles / sizeof k_known_roles[0]; ++i) {
      known = known || strcmp(role, k_known_roles[i]) == 0;
    }
    if (!known) {
      refuse(r, k, "services.%s: unknown role (roles: %s)", role, role_list);
      return false;
    }
    if (v == NULL || v->type != YAML_SCALAR_NODE || is_null(v)) {
      refuse(r, v, "services.%s: expected an executable name or path", role);
      return false;
    }
    bool seen = false;
    for (int i = 0; i < s->n_roles; ++i) seen = seen || strcmp(s->roles[i], role) == 0;
    if (!seen) uav_copy_string(s->roles[s->n_roles++], UAV_ROLE_NAME_SIZE, role);
  }
  static const char *const required[] = {"dynamics", "controller"};
  for (size_t i = 0; i < 2; ++i) {
    bool has = false;
    for (int j = 0; j < s->n_roles; ++j) has = has || strcmp(s->roles[j], required[i]) == 0;
    if (!has) {
      refuse(r, services, "services.%s: missing (every run has it)", required[i]);
      return false;
    }
  }
  return true;
}

static void set_defaults(struct uav_scenario *s) {
  memset(s, 0, sizeof *s);
  s->duration_s = 30.0;
  s->rate_hz = 100.0;
  s->realtime = false;
  s->vehicle_id = 1;
  s->ready_timeout_s = 30.0;
  s->observers = 0;
  s->target_kind = UAV_TARGET_SINE;
  s->target_start_m[0] = 0.0;
  s->target_start_m[1] = 0.0;
  s->target_heading_rad = 0.0;
  s->target_speed_mps = 0.8;
  s->target_start_delay_s = 0.0;
  s->target_seed = 5678;
}

bool uav_scenario_load(const char *path, struct uav_scenario *s) {
  set_defaults(s);
  uav_copy_string(s->file, sizeof s->file, path);
  struct reader r;
  r.file = path;
  FILE *f = fopen(path, "rb");
  if (f == NULL) {
    uav_log("%s: cannot open the scenario file (%s)", path, strerror(errno));
    return false;
  }
  yaml_parser_t parser;
  yaml_parser_initialize(&parser);
  yaml_parser_set_input_file(&parser, f);
  const int loaded = yaml_parser_load(&parser, &r.doc);
  if (!loaded) {
    uav_log("%s:%d: not valid YAML: %s", path, (int)parser.problem_mark.line + 1,
            parser.problem != NULL ? parser.problem : "parse error");
    yaml_parser_delete(&parser);
    fclose(f);
    return false;
  }
  yaml_parser_delete(&parser);
  fclose(f);

  bool ok = true;
  yaml_node_t *root = yaml_document_get_root_node(&r.doc);
  yaml_node_t *run = NULL, *target = NULL;
  if (root == NULL || root->type != YAML_MAPPING_NODE) {
    uav_log("%s: expected a map of sections at the top level", path);
    ok = false;
  }
  ok = ok && section(&r, root, "run", &run) && load_run(&r, run, s);
  ok = ok && section(&r, root, "target", &target) && load_target(&r, target, s);
  ok = ok && load_services(&r, root, s);
  yaml_document_delete(&r.doc);
  return ok;
}
