#pragma once
// The one reader behind every parameter file: unknown keys, missing keys, wrong types
// and values out of range are refused with file:line, the key and the allowed range.
// Start-up code only (allocates, throws ConfigError).
#include <cmath>
#include <set>
#include <span>
#include <sstream>
#include <string>

#include <yaml-cpp/yaml.h>

#include "convoy/config/controller_config.hpp"

namespace convoy::config {
namespace detail {

inline constexpr int kMaxParamSize = 4;

inline std::string where(const std::string& source, const YAML::Mark& m) {
  std::ostringstream os;
  os << source;
  if (m.line >= 0) os << ":" << (m.line + 1);
  return os.str();
}

template <class T>
std::string range_text(const BasicParamSpec<T>& s) {
  std::ostringstream os;
  os << "allowed " << (s.integer ? "whole numbers in " : "") << "[" << s.min << ", " << s.max << "]";
  if (s.unit && *s.unit) os << " " << s.unit;
  return os.str();
}

[[noreturn]] inline void fail(const std::string& at, const std::string& msg) { throw ConfigError(at + ": " + msg); }

inline void collect_keys(const YAML::Node& node, const std::string& prefix, const std::string& source,
                         const std::set<std::string>& known, const std::set<std::string>& sections) {
  for (const auto& kv : node) {
    const std::string name = kv.first.as<std::string>();
    const std::string key = prefix.empty() ? name : prefix + "." + name;
    if (known.count(key)) continue;
    if (sections.count(key)) {
      if (!kv.second.IsMap()) fail(where(source, kv.second.Mark()), "key '" + key + "' must be a map");
      collect_keys(kv.second, key, source, known, sections);
      continue;
    }
    fail(where(source, kv.first.Mark()), "unknown key '" + key + "'");
  }
}

inline YAML::Node lookup(const YAML::Node& root, const std::string& dotted) {
  // Node::operator= assigns through to the tree in yaml-cpp; reset() rebinds.
  YAML::Node n;
  n.reset(root);
  std::size_t start = 0;
  for (;;) {
    const std::size_t dot = dotted.find('.', start);
    const std::string part = dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!n.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node next = n[part];
    if (!next) return YAML::Node(YAML::NodeType::Undefined);
    n.reset(next);
    if (dot == std::string::npos) return n;
    start = dot + 1;
  }
}

template <class T>
double read_number(const YAML::Node& n, const std::string& key, const std::string& source,
                   const BasicParamSpec<T>& s) {
  if (!n.IsScalar()) fail(where(source, n.Mark()), "key '" + key + "' must be a number; " + range_text(s));
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(where(source, n.Mark()), "key '" + key + "' must be a number, got '" + n.Scalar() + "'; " + range_text(s));
  }
  if (!std::isfinite(v) || v < s.min || v > s.max || (s.integer && v != std::floor(v))) {
    std::ostringstream os;
    os << "key '" << key << "' = " << n.Scalar() << " is out of range; " << range_text(s);
    fail(where(source, n.Mark()), os.str());
  }
  return v;
}

}  // namespace detail

// Checks `root` against the schema (plus `other_keys`, read by the caller) and assigns
// every parameter into `out`. All schema keys are required.
template <class T>
void read_schema(const YAML::Node& root, std::span<const BasicParamSpec<T>> schema, const std::string& source,
                 T& out, std::span<const char* const> other_keys = {}) {
  using namespace detail;
  std::set<std::string> known, sections;
  auto add = [&](const char* key) {
    known.insert(key);
    std::string k = key;
    for (std::size_t dot = k.rfind('.'); dot != std::string::npos; dot = k.rfind('.')) {
      k = k.substr(0, dot);
      sections.insert(k);
    }
  };
  for (const auto& s : schema) add(s.key);
  for (const char* k : other_keys) add(k);
  collect_keys(root, "", source, known, sections);

  for (const auto& s : schema) {
    const YAML::Node n = lookup(root, s.key);
    if (!n.IsDefined() || n.IsNull()) fail(source, std::string("missing key '") + s.key + "'; " + range_text(s));
    double dst[kMaxParamSize] = {};
    if (s.size == 1) {
      dst[0] = read_number(n, s.key, source, s);
    } else {
      if (!n.IsSequence() || static_cast<int>(n.size()) != s.size) {
        fail(where(source, n.Mark()), std::string("key '") + s.key + "' must be a list of " +
                                          std::to_string(s.size) + " numbers (" + s.unit + ")");
      }
      for (int i = 0; i < s.size; ++i) {
        dst[i] = read_number(n[static_cast<std::size_t>(i)], std::string(s.key) + "[" + std::to_string(i) + "]",
                             source, s);
      }
    }
    s.assign(out, dst);
  }
}

}  // namespace convoy::config
