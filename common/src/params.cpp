#include "uav/params.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <map>
#include <sstream>

namespace uav {
namespace {

std::string where_of(const std::string& file, const std::string& section, const std::string& key,
                     const YAML::Node& node) {
  std::ostringstream s;
  s << file;
  if (node.Mark().line >= 0) s << ":" << node.Mark().line + 1;
  s << ": " << (section.empty() ? "" : section + ".") << key;
  return s.str();
}

std::string scalar_text(const YAML::Node& node) {
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a map";
  return "nothing";
}

double parse_number(const YAML::Node& node, const std::string& where) {
  if (!node.IsScalar()) throw ParamError(where + ": expected a number, got " + scalar_text(node));
  const std::string& s = node.Scalar();
  std::size_t used = 0;
  double v = 0.0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != s.size()) {
    throw ParamError(where + ": expected a number, got '" + s + "'");
  }
  if (!std::isfinite(v)) throw ParamError(where + " = " + s + " is not a finite number");
  return v;
}

std::string range_text(double min, double max, const std::string& unit) {
  return "[" + format_number(min) + ", " + format_number(max) + "]" +
         (unit.empty() ? "" : " " + unit);
}

void check_range(double v, double min, double max, const std::string& unit,
                 const std::string& where) {
  if (v < min || v > max) {
    throw ParamError(where + " = " + format_number(v) + " is out of range " +
                     range_text(min, max, unit));
  }
}

}  // namespace

std::string format_number(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

Schema& Schema::number(const std::string& key, double* field, double min, double max,
                       const std::string& unit, const std::string& meaning) {
  entries_.push_back({key, range_text(min, max, unit), meaning,
                      [=](const YAML::Node& n, const std::string& where) {
                        const double v = parse_number(n, where);
                        check_range(v, min, max, unit, where);
                        *field = v;
                      },
                      [=]() { return format_number(*field); },
                      [=](ValueSink& sink) { sink.number(key, *field); }});
  return *this;
}

Schema& Schema::integer(const std::string& key, std::uint32_t* field, double min, double max,
                        const std::string& meaning) {
  entries_.push_back({key, range_text(min, max, "(integer)"), meaning,
                      [=](const YAML::Node& n, const std::string& where) {
                        const double v = parse_number(n, where);
                        if (v != std::floor(v)) {
                          throw ParamError(where + " = " + n.Scalar() + " is not an integer");
                        }
                        check_range(v, min, max, "", where);
                        *field = static_cast<std::uint32_t>(v);
                      },
                      [=]() { return std::to_string(*field); },
                      [=](ValueSink& sink) { sink.integer(key, *field); }});
  return *this;
}

Schema& Schema::flag(const std::string& key, bool* field, const std::string& meaning) {
  entries_.push_back({key, "true | false", meaning,
                      [=](const YAML::Node& n, const std::string& where) {
                        if (n.IsScalar()) {
                          const std::string& s = n.Scalar();
                          if (s == "true" || s == "yes" || s == "on") {
                            *field = true;
                            return;
                          }
                          if (s == "false" || s == "no" || s == "off") {
                            *field = false;
                            return;
                          }
                        }
                        throw ParamError(where + ": expected true or false, got " + scalar_text(n));
                      },
                      [=]() { return std::string(*field ? "true" : "false"); },
                      [=](ValueSink& sink) { sink.flag(key, *field); }});
  return *this;
}

Schema& Schema::text(const std::string& key, std::string* field, const std::string& meaning) {
  entries_.push_back({key, "text", meaning,
                      [=](const YAML::Node& n, const std::string& where) {
                        if (!n.IsScalar() || n.Scalar().empty()) {
                          throw ParamError(where + ": expected a non-empty text, got " +
                                           scalar_text(n));
                        }
                        *field = n.Scalar();
                      },
                      [=]() { return *field; },
                      [=](ValueSink& sink) { sink.text(key, *field); }});
  return *this;
}

Schema& Schema::vector_impl(const std::string& key, double* data, std::size_t size, double min,
                            double max, const std::string& unit, const std::string& meaning) {
  entries_.push_back(
      {key, std::to_string(size) + " values in " + range_text(min, max, unit), meaning,
       [=](const YAML::Node& n, const std::string& where) {
         if (!n.IsSequence() || n.size() != size) {
           throw ParamError(where + ": expected a list of " + std::to_string(size) +
                            " numbers, got " + scalar_text(n) +
                            (n.IsSequence() ? " of " + std::to_string(n.size()) : ""));
         }
         for (std::size_t i = 0; i < size; ++i) {
           const std::string w = where + "[" + std::to_string(i) + "]";
           const double v = parse_number(n[i], w);
           check_range(v, min, max, unit, w);
           data[i] = v;
         }
       },
       [=]() {
         std::string s = "[";
         for (std::size_t i = 0; i < size; ++i) s += (i ? ", " : "") + format_number(data[i]);
         return s + "]";
       },
       [=](ValueSink& sink) { sink.numbers(key, data, size); }});
  return *this;
}

Schema& Schema::choice_impl(const std::string& key, const std::vector<std::string>& spelled,
                            std::function<bool(const std::string&)> set,
                            std::function<std::string()> get, const std::string& meaning) {
  std::string options;
  for (const auto& s : spelled) options += (options.empty() ? "" : " | ") + s;
  entries_.push_back({key, options, meaning,
                      [=](const YAML::Node& n, const std::string& where) {
                        if (!n.IsScalar() || !set(n.Scalar())) {
                          throw ParamError(where + " = " + scalar_text(n) + " is not one of " +
                                           options);
                        }
                      },
                      get, [=](ValueSink& sink) { sink.text(key, get()); }});
  return *this;
}

void Schema::apply(const YAML::Node& node, const std::string& file) const {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) {
    throw ParamError(where_of(file, "", section_, node) + ": expected a map of parameters, got " +
                     scalar_text(node));
  }
  std::map<std::string, int> seen;  // key -> line, to refuse a key given twice
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) {
      throw ParamError(where_of(file, section_, "?", kv.first) + ": a key must be a name, got " +
                       scalar_text(kv.first));
    }
    const std::string key = kv.first.Scalar();
    const auto [first, fresh] = seen.emplace(key, kv.first.Mark().line + 1);
    if (!fresh) {
      throw ParamError(where_of(file, section_, key, kv.first) + ": duplicate key (first at line " +
                       std::to_string(first->second) + "): only one of them could count");
    }
    const Entry* entry = nullptr;
    for (const auto& e : entries_) {
      if (e.key == key) entry = &e;
    }
    if (entry == nullptr) {
      std::string known;
      for (const auto& e : entries_) known += (known.empty() ? "" : ", ") + e.key;
      throw ParamError(where_of(file, section_, key, kv.first) +
                       ": unknown key (known keys: " + known + ")");
    }
    entry->assign(kv.second, where_of(file, section_, key, kv.second));
  }
}

void Schema::emit(ValueSink& sink) const {
  for (const auto& e : entries_) e.emit(sink);
}

std::string Schema::describe() const {
  std::ostringstream s;
  for (const auto& e : entries_) {
    s << "  " << section_ << "." << e.key << " = " << e.current() << "  " << e.range << "  "
      << e.meaning << "\n";
  }
  return s.str();
}

}  // namespace uav
