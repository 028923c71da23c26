// Fuzz target: the scenario loader. Any text must either load (and then satisfy the declared
// ranges) or be refused with a ParamError; nothing else may escape, crash or hang.
#include <cstddef>
#include <cstdint>
#include <string>

#include "uav/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const uav::Scenario s = uav::Scenario::parse(text, "fuzz.yaml");
    // A loaded scenario is valid: a few of the invariants the loader promises.
    if (!(s.run.rate_hz >= 10.0 && s.run.rate_hz <= 1000.0)) __builtin_trap();
    if (!(s.avoidance.d_off > s.avoidance.d_on)) __builtin_trap();
    if (!s.services.has("dynamics") || !s.services.has("controller")) __builtin_trap();
  } catch (const uav::ParamError&) {
    // refused with a message: fine
  }
  return 0;
}
