// The example role, declared once (uav/roles.hpp).
#include "example.hpp"
#include "uav/roles.hpp"
#include "uav/scenario.hpp"

namespace uav::example {

roles::Role role() {
  roles::Role r;
  r.name = "example";
  r.executables = {"uav_example"};
  r.answers_ticks = true;
  r.start_order = 75;
  r.meaning = "an example of the tests' tree: counts the ticks the vehicle is airborne";
  r.topics = {roles::ack_row("sim/ack/example", "the example's lockstep answers")};
  r.sections = {{"example",
                 [](Scenario& s) {
                   ExampleConfig& c = s.config<ExampleConfig>("example");
                   Schema schema("example");
                   schema
                       .number("rate_hz", &c.rate_hz, 0.0, 1000.0, "Hz",
                               "its tick rate: 0 is run.rate_hz; else run.rate_hz must be a "
                               "multiple of it")
                       .number("min_height_m", &c.min_height_m, 0.0, 100.0, "m",
                               "a tick with the vehicle above this counts as airborne");
                   return schema;
                 },
                 [](const Scenario& s) { return s.config<ExampleConfig>("example").rate_hz; },
                 nullptr}};
  return r;
}

}  // namespace uav::example
