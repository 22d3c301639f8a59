#pragma once
// Strict YAML configuration: every key must be read by the code, or loading fails naming the unknown key and
// the file. Values carry their unit in the key name (`wheelbase_m`); degrees appear only in files and are
// converted where they are read (get_deg_as_rad).
#include <yaml-cpp/yaml.h>

#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace kart::config {

/// Any problem with a configuration: unknown key, wrong type, value out of range, unreadable file.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A map node being read. Reads mark keys as used; finish() rejects any key that was never read.
class Reader {
 public:
  /// `where` names the source for messages, e.g. "profiles/kart/vehicle.yaml: planner".
  Reader(YAML::Node node, std::string where);

  /// Loads a file; the top level must be a map.
  static Reader from_file(const std::string& path);
  /// Loads a file and applies overrides "a.b.c=VALUE" (VALUE is YAML), in order, as if the file said so.
  static Reader from_file(const std::string& path, const std::vector<std::string>& sets);
  /// Parses YAML text (tests build their options from inline text).
  static Reader from_string(const std::string& text, const std::string& where = "<string>");

  bool has(const std::string& key) const;

  /// Reads an optional key into `value` (left unchanged when absent). Throws ConfigError on a wrong type.
  template <typename T>
  void get(const std::string& key, T& value);
  /// Reads a key that must be present.
  template <typename T>
  T require(const std::string& key);
  /// Reads an angle given in degrees in the file into radians.
  void get_deg_as_rad(const std::string& key, double& value_rad);
  void get_deg_as_rad(const std::string& key, float& value_rad);
  /// A nested map. The child's keys are checked when the child's finish() runs; finish() here also checks it.
  Reader child(const std::string& key);
  /// A file's top-level section: like child(), but a file without it (empty, or another kind of file) is an error.
  Reader section(const std::string& key);
  bool has_child(const std::string& key) const { return has(key); }

  /// Throws ConfigError when the map holds keys that were never read.
  void finish();

  const std::string& where() const { return where_; }
  [[noreturn]] void fail(const std::string& key, const std::string& reason) const;

 private:
  YAML::Node node_;
  std::string where_;
  std::set<std::string> used_;
  std::vector<Reader> children_;
};

/// Throws ConfigError "<where>: <key>: <reason>" unless `ok`.
void require_that(bool ok, const std::string& where, const std::string& key, const std::string& reason);

// --- template definitions ---
template <typename T>
void Reader::get(const std::string& key, T& value) {
  used_.insert(key);
  YAML::Node v = node_[key];
  if (!v) return;
  try {
    value = v.as<T>();
  } catch (const YAML::Exception& e) {
    fail(key, std::string("wrong type or value (") + e.msg + ")");
  }
}

template <typename T>
T Reader::require(const std::string& key) {
  if (!has(key)) fail(key, "is required but missing");
  T value{};
  get(key, value);
  return value;
}

}  // namespace kart::config
