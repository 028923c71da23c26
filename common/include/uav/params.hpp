// Parameters declared once, with their range: a Schema binds each YAML key of a section to a
// field of a plain config struct, with min, max, unit and one line of meaning. The field's
// initial value is the default. apply() refuses a wrong value naming the file, key, value and the
// allowed range, and refuses unknown keys, so a typo never silently falls back to a default.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace YAML {
class Node;
}

namespace uav {

// A parameter or scenario file that cannot be used. what() names file, key, value, range.
class ParamError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Receives values by type: a schema's current values (Schema::emit), a scenario's resolved ones
// (Scenario::emit), for writers of a typed format such as JSON.
class ValueSink {
 public:
  virtual ~ValueSink() = default;
  virtual void number(const std::string& key, double v) = 0;
  virtual void integer(const std::string& key, std::uint64_t v) = 0;
  virtual void flag(const std::string& key, bool v) = 0;
  virtual void text(const std::string& key, const std::string& v) = 0;  // texts and choices
  virtual void numbers(const std::string& key, const double* v, std::size_t n) = 0;
  // A map (key empty: an item of the list being written) or a list, closed by close().
  virtual void open_map(const std::string& key) = 0;
  virtual void open_list(const std::string& key) = 0;
  virtual void close() = 0;
};

class Schema {
 public:
  explicit Schema(std::string section) : section_(std::move(section)) {}

  Schema& number(const std::string& key, double* field, double min, double max,
                 const std::string& unit, const std::string& meaning);
  Schema& integer(const std::string& key, std::uint32_t* field, double min, double max,
                  const std::string& meaning);
  Schema& flag(const std::string& key, bool* field, const std::string& meaning);
  Schema& text(const std::string& key, std::string* field, const std::string& meaning);
  template <std::size_t N>
  Schema& vector(const std::string& key, std::array<double, N>* field, double min, double max,
                 const std::string& unit, const std::string& meaning) {
    return vector_impl(key, field->data(), N, min, max, unit, meaning);
  }
  // An enumeration spelled as one of `names` in the file.
  template <typename E>
  Schema& choice(const std::string& key, E* field, std::vector<std::pair<std::string, E>> names,
                 const std::string& meaning) {
    std::vector<std::string> spelled;
    for (const auto& n : names) spelled.push_back(n.first);
    auto set = [field, names](const std::string& s) {
      for (const auto& n : names) {
        if (n.first == s) {
          *field = n.second;
          return true;
        }
      }
      return false;
    };
    auto get = [field, names]() {
      for (const auto& n : names) {
        if (n.second == *field) return n.first;
      }
      return std::string("?");
    };
    return choice_impl(key, spelled, set, get, meaning);
  }

  // Assigns every key present in `node` (a map, or null for "all defaults"); throws ParamError.
  void apply(const YAML::Node& node, const std::string& file) const;

  // One line per parameter: key, default, range, unit, meaning.
  std::string describe() const;

  // Every parameter's current value, typed, in declaration order.
  void emit(ValueSink& sink) const;

  const std::string& section() const { return section_; }

 private:
  struct Entry {
    std::string key;
    std::string range;  // "[min, max] unit" or the choices
    std::string meaning;
    std::function<void(const YAML::Node&, const std::string& where)> assign;
    std::function<std::string()> current;
    std::function<void(ValueSink&)> emit;
  };
  Schema& vector_impl(const std::string& key, double* data, std::size_t n, double min, double max,
                      const std::string& unit, const std::string& meaning);
  Schema& choice_impl(const std::string& key, const std::vector<std::string>& spelled,
                      std::function<bool(const std::string&)> set, std::function<std::string()> get,
                      const std::string& meaning);
  std::string section_;
  std::vector<Entry> entries_;
};

// Formats a number the way the error messages and --help show it.
std::string format_number(double v);

}  // namespace uav
