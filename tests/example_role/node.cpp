// uav_example: reads vehicle/state each tick, answers each tick on sim/ack/example, and at the end
// says on stderr how many ticks the vehicle was above example.min_height_m.
#include <iostream>

#include "example.hpp"
#include "uav/service.hpp"

namespace uav::example {
namespace {

const char* kAbout =
    "uav_example: an example role of the tests' tree. Reads vehicle/state each tick, answers\n"
    "the tick on sim/ack/example, and at the end prints how many ticks the vehicle was above\n"
    "example.min_height_m.\n";

class ExampleService final : public service::Service {
 public:
  explicit ExampleService(const ServiceOptions& o)
      : Service("example", o, service::Kind::kTicking) {}
  ~ExampleService() override {
    if (steps_ > 0) std::cerr << "uav_example: airborne ticks " << airborne_ << "\n";
  }

 private:
  void step(const service::TickInfo&) override {
    const ExampleConfig& c = scenario().config<ExampleConfig>("example");
    ++steps_;
    if (state_ && state_->position_m()[2] > c.min_height_m) ++airborne_;
  }
  service::Input<msg::VehicleState>& state_ = input<msg::VehicleState>(
      service::Tick::kCurrent, service::Need::kRequired, "the vehicle's height");
  long steps_ = 0, airborne_ = 0;  // ticks stepped, and of them airborne
};

}  // namespace
}  // namespace uav::example

namespace uav::example {
service::Factory factory() { return service::factory_of<ExampleService>("uav_example", kAbout); }
}  // namespace uav::example
