// The recorder's files: one CSV per topic, each row whole (recorder/csv_file.hpp), for the
// recorder and for uav_metrics, which writes the ground truth's files again from run.mcap.
#pragma once

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>

namespace uav::recorder {

// A file the recorder cannot write: "PATH: CAUSE" (errno's text, e.g. "No space left on device").
inline std::runtime_error write_error(const std::string& path, const char* doing = nullptr) {
  const int e = errno;
  return std::runtime_error(path + ": " + (doing ? std::string(doing) + ": " : std::string()) +
                            (e != 0 ? std::strerror(e) : "write failed"));
}

// One CSV file per topic; rows at full double precision so two runs compare byte for byte.
// Every write is checked: a row the disk did not take throws, naming the file and the cause,
// instead of leaving a recording that silently stops. The file of a per-vehicle topic in a run of
// several vehicles (keyed) has a first column vehicle_id, so that it splits by vehicle; in a run of
// one it has not, and its bytes are those of a run before there were several.
class Csv {
 public:
  Csv(std::string path, std::string header, bool keyed = false)
      : path_(std::move(path)),
        header_(keyed ? "vehicle_id," + header : std::move(header)),
        keyed_(keyed) {}
  // enabled = false (run.csv off): the file is never made and every row is dropped.
  // Rows are kept here and handed to the file whole (unbuffered: one write of whole rows), at
  // flush() or when kPending bytes wait, so a recorder killed at any moment leaves no row cut.
  void open(bool enabled = true) {
    off_ = !enabled;
    if (off_) return;
    errno = 0;
    out_.rdbuf()->pubsetbuf(nullptr, 0);
    out_.open(path_);
    if (!out_) throw write_error(path_, "cannot open for writing");
    pending_ = header_ + "\n";
    write_pending();
  }
  template <typename... T>
  void row(const T&... values) {
    if (off_) return;
    bool first = true;
    ((pending_ += (first ? "" : ","), pending_ += format(values), first = false), ...);
    pending_ += '\n';
    if (pending_.size() >= kPending) write_pending();
  }
  // A row of vehicle `vehicle_id`: the id first in a keyed file.
  template <typename... T>
  void row_of(std::uint32_t vehicle_id, const T&... values) {
    if (keyed_) {
      row(vehicle_id, values...);
    } else {
      row(values...);
    }
  }
  // A row of sample `m`: its vehicle (in a keyed file), tick and time, then `values`.
  template <typename Msg, typename... T>
  void sample(const Msg& m, const T&... values) {
    row_of(m.vehicle_id(), m.tick(), m.time_s(), values...);
  }
  void flush() {
    if (off_) return;
    write_pending();
    errno = 0;
    out_.flush();
    check();
  }
  // Flushes and closes: a file written once, at the end.
  void close() {
    if (off_) return;
    write_pending();
    errno = 0;
    out_.close();
    check();
  }

 private:
  static constexpr std::size_t kPending = 1 << 16;
  void write_pending() {
    if (pending_.empty()) return;
    errno = 0;  // so the cause read after a failed write is that write's
    out_.write(pending_.data(), static_cast<std::streamsize>(pending_.size()));
    pending_.clear();
    check();
  }
  void check() const {
    if (!out_) throw write_error(path_);
  }
  static std::string format(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
  }
  static std::string format(bool v) { return v ? "1" : "0"; }
  template <typename I, typename = std::enable_if_t<std::is_integral_v<I>>>
  static std::string format(I v) {
    return std::to_string(v);
  }
  static std::string format(const std::string& v) {
    std::string s = "\"";
    for (char c : v) s += (c == '"') ? std::string("\"\"") : std::string(1, c);
    return s + "\"";
  }
  // An array or a tuple: its elements, one column each.
  template <typename T, std::size_t N>
  static std::string format(const std::array<T, N>& a) {
    std::string s;
    for (std::size_t i = 0; i < N; ++i) s += (i ? "," : "") + format(a[i]);
    return s;
  }
  template <typename... T>
  static std::string format(const std::tuple<T...>& t) {
    return std::apply(
        [](const T&... v) {
          std::string s;
          bool first = true;
          ((s += (first ? "" : ",") + format(v), first = false), ...);
          return s;
        },
        t);
  }
  std::string path_, header_;
  bool keyed_ = false;
  std::ofstream out_;
  std::string pending_;  // whole rows not yet handed to the file
  bool off_ = false;
};

}  // namespace uav::recorder
