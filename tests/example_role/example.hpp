// An example role of the tests' tree alone (integration_example_role): it shows that a role is
// its folder and one line (tests/CMakeLists.txt), with nothing else edited. Its settings live in
// the scenario's type-erased store, as any role's that uav_core does not know.
#pragma once

namespace uav::example {

// The example: section.
struct ExampleConfig {
  double rate_hz = 0.0;       // [Hz] its tick rate; 0: run.rate_hz
  double min_height_m = 0.5;  // [m] a tick with the vehicle above this counts as airborne
};

}  // namespace uav::example
