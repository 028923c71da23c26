// uav_scenario: validates a scenario file and prints what deploy/run.sh needs from it.
//   uav_scenario check FILE      exit 0 if valid (what is valid but likely not meant, such as wind
//                                on a vehicle without drag, as warnings on stderr); else the
//                                error (file, key, value, range), exit 2.
//                                With obstacles it also checks the geometry: the target's start
//                                and goal and the vehicle's start clear of every obstacle and
//                                inside target.bounds, and a planned target's goal reachable (it
//                                runs the planner), so a bad world is refused before any service.
//   uav_scenario services FILE   "role executable" per line, in start order
//   uav_scenario info FILE       name, duration_s, mode, vehicle_id, composed, csv as key=value
//   uav_scenario derive FILE OUT [--duration S] [--set SECTION.KEY=VALUE]...
//                                FILE with the overrides applied, written to OUT once the result
//                                passes every check the file itself does (VALUE is YAML: 2.5,
//                                true, [1, 2, 3]); run.name stays FILE's unless it is set.
//   uav_scenario resolve FILE    the scenario as the services load it, as JSON: every section
//                                with every key (defaults included), world.obstacles and
//                                walkers, services, vehicles and people (for the tools)
//   uav_scenario params          every declared parameter with default, range, unit, meaning
//   uav_scenario topics [--json] the topic table, tab-separated: name, type, lockstep QoS,
//                                realtime QoS, recorder QoS, latched, meaning; as JSON also
//                                per_vehicle (a run of several vehicles: a vehicle_id column)
//                                and the recorder's CSV file
//   uav_scenario roles [--json]  the registry of roles (uav/roles.hpp) in start order,
//                                tab-separated: name, default executable, required, answers
//                                ticks, meaning, every executable (space-separated), control
//                                (on the control path: SCHED_FIFO in realtime runs) or -
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "target/planner.hpp"
#include "uav/fatal.hpp"
#include "uav/roles.hpp"
#include "uav/scenario.hpp"
#include "uav/topic_table.hpp"
#include "uav/world.hpp"

namespace {

const char* kUsage =
    "usage: uav_scenario check|services|info|resolve FILE\n"
    "       uav_scenario derive FILE OUT [--duration S] [--set SECTION.KEY=VALUE]...\n"
    "       uav_scenario params|topics [--json]|roles [--json]\n"
    "Validates a uav-follow scenario file and prints what deploy/run.sh needs from it.\n";

// The geometry of a scenario with obstacles; throws uav::ParamError naming the key.
void check_geometry(const uav::Scenario& s) {
  if (s.world.empty()) return;
  const std::unique_ptr<octomap::OcTree> map = uav::world::build_map(s.world);
  const uav::world::Clearance clearance(*map);
  const auto& b = s.target.bounds_m;
  const auto& v = s.vehicle.initial_position_m;
  const std::string where = "(" + uav::format_number(v[0]) + ", " + uav::format_number(v[1]) +
                            ", " + uav::format_number(v[2]) + ")";
  if (v[0] < b[0] || v[0] > b[1] || v[1] < b[2] || v[1] > b[3]) {
    throw uav::ParamError(s.file + ": vehicle.initial_position_m = " + where +
                          " lies outside target.bounds, the world of the run");
  }
  if (clearance.clearance(uav::math::Vec3(v[0], v[1], v[2]), s.vehicle.radius_m) < 0.0) {
    throw uav::ParamError(s.file + ": vehicle.initial_position_m = " + where +
                          ": the vehicle (radius vehicle.radius_m = " +
                          uav::format_number(s.vehicle.radius_m) + ") starts inside an obstacle");
  }
  if (s.target.kind != uav::TargetKind::kPlanner) return;
  try {
    // The planner refuses a start or goal outside the bounds or inside an obstacle, and a goal
    // it cannot reach, naming which; it is deterministic, so the service will plan the same.
    uav::target::plan_path(*map, s.target);
  } catch (const std::exception& e) {
    throw uav::ParamError(s.file + ": target: " + e.what());
  }
}

// The scenario's resolved values as JSON, in declaration order: maps and lists as the sink
// opens them.
class JsonSink final : public uav::ValueSink {
 public:
  JsonSink() : stack_{&root_} {}
  void number(const std::string& key, double v) override { put(key, v); }
  void integer(const std::string& key, std::uint64_t v) override { put(key, v); }
  void flag(const std::string& key, bool v) override { put(key, v); }
  void text(const std::string& key, const std::string& v) override { put(key, v); }
  void numbers(const std::string& key, const double* v, std::size_t n) override {
    put(key, nlohmann::ordered_json(std::vector<double>(v, v + n)));
  }
  void open_map(const std::string& key) override {
    stack_.push_back(&put(key, nlohmann::ordered_json::object()));
  }
  void open_list(const std::string& key) override {
    stack_.push_back(&put(key, nlohmann::ordered_json::array()));
  }
  void close() override { stack_.pop_back(); }
  const nlohmann::ordered_json& root() const { return root_; }

 private:
  // Into the innermost map under `key`, or appended to the innermost list.
  nlohmann::ordered_json& put(const std::string& key, nlohmann::ordered_json value) {
    nlohmann::ordered_json& top = *stack_.back();
    if (top.is_array()) {
      top.push_back(std::move(value));
      return top.back();
    }
    return top[key] = std::move(value);
  }
  nlohmann::ordered_json root_ = nlohmann::ordered_json::object();
  std::vector<nlohmann::ordered_json*> stack_;
};

// `derive`: the overrides applied to FILE's YAML, checked as a file is, written to OUT.
int derive(int argc, char** argv) {
  if (argc < 4) {
    std::cerr << kUsage;
    return 2;
  }
  const std::string file = argv[2], out = argv[3];
  uav::Scenario original;
  try {
    original = uav::Scenario::load(file);
  } catch (const uav::ParamError& e) {
    std::cerr << "invalid scenario: " << e.what() << "\n";
    return 2;
  }
  std::vector<std::string> overrides;
  for (int i = 4; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--set" || a == "--duration") && i + 1 < argc) {
      overrides.push_back(a == "--set" ? argv[++i] : "run.duration_s=" + std::string(argv[++i]));
    } else {
      std::cerr << "uav_scenario derive: unexpected argument '" << a << "'\n" << kUsage;
      return 2;
    }
  }
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  // Each section its own copy: a section may be an alias of another (`target: *a`), and an
  // override of one must not change the other too (yaml-cpp's nodes share an alias's data).
  YAML::Node root(YAML::NodeType::Map);
  {
    const YAML::Node loaded = YAML::Load(text.str());
    if (loaded.IsMap()) {
      for (const auto& kv : loaded) root[kv.first] = YAML::Clone(kv.second);
    }
  }
  for (const std::string& o : overrides) {
    const auto eq = o.find('=');
    const auto dot = o.find('.');
    if (eq == std::string::npos || dot == std::string::npos || dot == 0 || dot + 1 >= eq ||
        o.find('.', dot + 1) < eq) {
      std::cerr << "invalid override '" << o << "': expected SECTION.KEY=VALUE, e.g. "
                << "run.duration_s=60\n";
      return 2;
    }
    const std::string section = o.substr(0, dot), key = o.substr(dot + 1, eq - dot - 1);
    YAML::Node value;
    try {
      value = YAML::Load(o.substr(eq + 1));
    } catch (const YAML::Exception& e) {
      std::cerr << "invalid override '" << o << "': the value is not YAML: " << e.msg << "\n";
      return 2;
    }
    if (!root[section] || !root[section].IsMap()) root[section] = YAML::Node(YAML::NodeType::Map);
    root[section][key] = value;
  }
  if (!root["run"]["name"]) root["run"]["name"] = original.run.name;
  YAML::Emitter emitter;
  emitter << root;
  // Checked exactly as a file is (the same loader, the same geometry checks), before it exists.
  const std::string label = file + " with the overrides";
  try {
    const uav::Scenario derived = uav::Scenario::parse(emitter.c_str(), label);
    check_geometry(derived);
    // The file's own warnings were told by `check`: only what the overrides bring.
    const std::vector<std::string> before = original.warnings();
    for (const std::string& w : derived.warnings()) {
      const std::string as_file =
          w.substr(0, label.size()) == label ? file + w.substr(label.size()) : w;
      if (std::find(before.begin(), before.end(), as_file) == before.end()) {
        std::cerr << "warning: " << w << "\n";
      }
    }
  } catch (const uav::ParamError& e) {
    // The file itself passed: the overrides made it invalid. A line number would be one of the
    // text written here, not of FILE: name the overrides instead.
    std::string what = e.what();
    std::size_t digits = label.size() + 1;
    while (digits < what.size() && std::isdigit(static_cast<unsigned char>(what[digits]))) ++digits;
    if (what.compare(0, label.size() + 1, label + ":") == 0 && digits > label.size() + 1 &&
        what.compare(digits, 2, ": ") == 0) {
      what = label + what.substr(digits);
    }
    std::string given;
    for (const std::string& o : overrides) given += (given.empty() ? "" : ", ") + o;
    std::cerr << "invalid scenario: " << what << " (overrides: " << given << ")\n";
    return 2;
  }
  std::ofstream f(out);
  f << "# " << file << " with the overrides:";
  for (const std::string& o : overrides) f << " " << o;
  f << "\n" << emitter.c_str() << "\n";
  f.close();
  if (!f) {
    std::cerr << "uav_scenario derive: cannot write " << out << "\n";
    return 1;
  }
  return 0;
}

int run(int argc, char** argv) {
  if (argc >= 2 && (std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h")) {
    std::cout << kUsage << "Roles (uav_scenario roles): " << uav::table::role_list() << "\n";
    return 0;
  }
  if (argc == 2 && std::string(argv[1]) == "params") {
    std::cout << uav::describe_parameters();
    return 0;
  }
  const bool json = argc == 3 && std::string(argv[2]) == "--json";
  if ((argc == 2 || json) && std::string(argv[1]) == "topics") {
    nlohmann::ordered_json out = nlohmann::ordered_json::array();
    for (const auto& t : uav::table::topics()) {
      if (!json) {
        std::cout << t.name << "\t" << t.type << "\t" << t.lockstep << "\t" << t.realtime << "\t"
                  << t.record << "\t" << (t.latched ? "latched" : "per-tick") << "\t" << t.meaning
                  << "\n";
        continue;
      }
      std::string csv(t.name);
      std::replace(csv.begin(), csv.end(), '/', '_');
      out.push_back({{"name", std::string(t.name)},
                     {"type", std::string(t.type)},
                     {"lockstep", std::string(t.lockstep)},
                     {"realtime", std::string(t.realtime)},
                     {"record", std::string(t.record)},
                     {"latched", t.latched},
                     {"per_vehicle", uav::table::per_vehicle(t.name)},
                     {"csv", csv + ".csv"},
                     {"meaning", std::string(t.meaning)}});
    }
    if (json) std::cout << out.dump(1) << "\n";
    return 0;
  }
  if ((argc == 2 || json) && std::string(argv[1]) == "roles") {
    nlohmann::ordered_json out = nlohmann::ordered_json::array();
    for (const auto& r : uav::roles::all()) {
      std::string executables, sections;
      for (const auto e : r.executables)
        executables += (executables.empty() ? "" : " ") + std::string(e);
      for (const auto& s : r.sections)
        sections += (sections.empty() ? "" : " ") + std::string(s.name);
      if (!json) {
        std::cout << r.name << "\t" << r.executables.front() << "\t"
                  << (r.required ? "required" : "optional") << "\t"
                  << (r.answers_ticks ? "ticks" : "-") << "\t" << r.meaning << "\t" << executables
                  << "\t" << (r.control_path ? "control" : "-") << "\n";
        continue;
      }
      nlohmann::ordered_json exes = nlohmann::ordered_json::array();
      for (const auto e : r.executables) exes.push_back(std::string(e));
      nlohmann::ordered_json topics = nlohmann::ordered_json::array();
      for (const auto& t : r.topics) topics.push_back(std::string(t.name));
      out.push_back({{"name", std::string(r.name)},
                     {"executables", exes},
                     {"required", r.required},
                     {"answers_ticks", r.answers_ticks},
                     {"control_path", r.control_path},
                     {"meaning", std::string(r.meaning)},
                     {"sections", sections},
                     {"writes", topics}});
    }
    if (json) std::cout << out.dump(1) << "\n";
    return 0;
  }
  if (argc >= 2 && std::string(argv[1]) == "derive") return derive(argc, argv);
  if (argc != 3) {
    std::cerr << kUsage;
    return 2;
  }
  const std::string command = argv[1];
  uav::Scenario s;
  try {
    s = uav::Scenario::load(argv[2]);
  } catch (const uav::ParamError& e) {
    std::cerr << "invalid scenario: " << e.what() << "\n";
    return 2;
  }
  if (command == "check") {
    try {
      check_geometry(s);
    } catch (const uav::ParamError& e) {
      std::cerr << "invalid scenario: " << e.what() << "\n";
      return 2;
    }
    for (const std::string& w : s.warnings()) std::cerr << "warning: " << w << "\n";
    return 0;
  } else if (command == "services") {
    for (const auto& row : uav::table::roles()) {
      const std::string role(row.name);
      if (s.services.has(role)) std::cout << role << " " << s.services.executables.at(role) << "\n";
    }
  } else if (command == "resolve") {
    JsonSink sink;
    s.emit(sink);
    // Shortest round-trip numbers: the tools read back the doubles the services use.
    std::cout << sink.root().dump(1) << "\n";
  } else if (command == "info") {
    std::cout << "name=" << s.run.name << "\nduration_s=" << s.run.duration_s
              << "\nmode=" << (s.run.mode == uav::TimeMode::kLockstep ? "lockstep" : "realtime")
              << "\nvehicle_id=" << s.run.vehicle_id << "\ncomposed=" << (s.run.composed ? 1 : 0)
              << "\ncsv=" << (s.run.csv ? 1 : 0) << "\n";
  } else {
    std::cerr << kUsage;
    return 2;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // A failure other than an invalid scenario (the map, the planner, memory) still says why.
  return uav::fatal::guarded_main("uav_scenario", [&] { return run(argc, argv); });
}
