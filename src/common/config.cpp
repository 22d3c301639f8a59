#include "kart/common/angles.hpp"
#include "kart/common/config.hpp"

#include <fstream>
#include <sstream>

namespace kart::config {

Reader::Reader(YAML::Node node, std::string where) : node_(std::move(node)), where_(std::move(where)) {
  if (node_ && !node_.IsNull() && !node_.IsMap()) throw ConfigError(where_ + ": expected a map of key: value");
}

Reader Reader::from_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError(path + ": cannot open the file");
  std::stringstream text;
  text << in.rdbuf();
  return from_string(text.str(), path);
}

Reader Reader::from_string(const std::string& text, const std::string& where) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(where + ":" + std::to_string(e.mark.line + 1) + ": YAML does not parse: " + e.msg);
  }
  if (!root || root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  return Reader(root, where);
}

Reader Reader::from_file(const std::string& path, const std::vector<std::string>& sets) {
  Reader r = from_file(path);
  for (const std::string& set : sets) {
    const auto eq = set.find('=');
    if (eq == std::string::npos || eq == 0)
      throw ConfigError(path + ": override '" + set + "' must be KEY.PATH=VALUE, e.g. sim.mount.pitch_deg=2");
    const std::string key = set.substr(0, eq), value = set.substr(eq + 1);
    YAML::Node value_node;
    try {
      value_node = YAML::Load(value);
    } catch (const YAML::Exception& e) {
      throw ConfigError(path + ": override '" + set + "': the value does not parse as YAML: " + e.msg);
    }
    // Walk the dotted path, creating maps where absent (the strict readers reject a key nobody reads). A
    // YAML::Node assigned with = overwrites what it refers to; reset() moves it to the child instead.
    YAML::Node at = r.node_;
    std::size_t b = 0;
    for (;;) {
      const auto dot = key.find('.', b);
      const std::string part = key.substr(b, dot == std::string::npos ? std::string::npos : dot - b);
      if (part.empty()) throw ConfigError(path + ": override '" + set + "': empty part in the key");
      if (!at.IsMap())
        throw ConfigError(path + ": override '" + set + "': '" + part + "' is inside a value, not a map");
      if (dot == std::string::npos) {
        at[part] = value_node;
        break;
      }
      if (!at[part].IsDefined() || at[part].IsNull()) at[part] = YAML::Node(YAML::NodeType::Map);
      at.reset(at[part]);
      b = dot + 1;
    }
  }
  return r;
}

bool Reader::has(const std::string& key) const { return node_ && node_[key].IsDefined() && !node_[key].IsNull(); }

void Reader::get_deg_as_rad(const std::string& key, double& value_rad) {
  double deg = value_rad / kDegToRad;
  get(key, deg);
  value_rad = deg * kDegToRad;
}

void Reader::get_deg_as_rad(const std::string& key, float& value_rad) {
  double v = value_rad;
  get_deg_as_rad(key, v);
  value_rad = static_cast<float>(v);
}

Reader Reader::child(const std::string& key) {
  used_.insert(key);
  YAML::Node n = node_ ? node_[key] : YAML::Node();
  if (n.IsDefined() && !n.IsNull() && !n.IsMap()) fail(key, "expected a map");
  if (!n.IsDefined() || n.IsNull()) n = YAML::Node(YAML::NodeType::Map);
  return Reader(n, where_ + ": " + key);
}

Reader Reader::section(const std::string& key) {
  if (!has(key)) fail(key, "the file needs a top-level '" + key + ":' map");
  return child(key);
}

void Reader::finish() {
  if (!node_ || !node_.IsMap()) return;
  for (const auto& kv : node_) {
    if (!kv.first.IsScalar()) {
      const int line = kv.first.Mark().line + 1;
      throw ConfigError(where_ + (line > 0 ? " (line " + std::to_string(line) + ")" : std::string()) +
                        ": a key must be a plain name, not a list or a map");
    }
    const std::string key = kv.first.Scalar();
    if (!used_.count(key)) {
      const int line = kv.first.Mark().line + 1;
      throw ConfigError(where_ + (line > 0 ? " (line " + std::to_string(line) + ")" : std::string()) +
                        ": unknown key '" + key + "'");
    }
  }
}

void Reader::fail(const std::string& key, const std::string& reason) const {
  throw ConfigError(where_ + ": " + key + ": " + reason);
}

void require_that(bool ok, const std::string& where, const std::string& key, const std::string& reason) {
  if (!ok) throw ConfigError(where + ": " + key + ": " + reason);
}

}  // namespace kart::config
