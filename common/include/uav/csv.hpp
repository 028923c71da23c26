// The record's CSV formatting (the recorder's <topic>.csv files): a field at full precision, so
// two runs compare byte for byte, and the rows of vehicle/state. Shared so that a program other
// than the recorder (uav_floor) writes the same bytes for the same samples.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "uav/types.hpp"

namespace uav::csv {

// A double as the record writes it: printf's %.17g (round-trips every double).
std::string field(double v);
// A flag: 1 or 0.
inline std::string field(bool v) { return v ? "1" : "0"; }
inline std::string field(std::int64_t v) { return std::to_string(v); }
inline std::string field(std::uint32_t v) { return std::to_string(v); }

// vehicle_state.csv: its header line and the row of a sample, without the line end. In a run of
// several vehicles (keyed) the file has a first column vehicle_id.
std::string vehicle_state_header(bool keyed);
std::string vehicle_state_row(const VehicleSample& v, std::optional<std::uint32_t> vehicle_id);

}  // namespace uav::csv
