#include "report.hpp"

#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

namespace kart::test {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

namespace {

// The value at `key` of the object `json` holds; nullopt for an empty text or a missing key.
std::optional<nlohmann::json> member(const std::string& json, const std::string& key) {
  if (json.find_first_not_of(" \t\r\n") == std::string::npos) return std::nullopt;
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(json);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(std::string("the report is not JSON: ") + e.what() + "\n" + json);
  }
  if (!doc.is_object()) throw std::runtime_error("the report is not a JSON object:\n" + json);
  const auto it = doc.find(key);
  if (it == doc.end()) return std::nullopt;
  return *it;
}

}  // namespace

std::optional<double> json_number(const std::string& json, const std::string& key) {
  const auto v = member(json, key);
  if (!v || !v->is_number()) return std::nullopt;
  return v->get<double>();
}

std::optional<std::string> json_text(const std::string& json, const std::string& key) {
  const auto v = member(json, key);
  if (!v || !v->is_string()) return std::nullopt;
  return v->get<std::string>();
}

std::optional<bool> json_bool(const std::string& json, const std::string& key) {
  const auto v = member(json, key);
  if (!v || !v->is_boolean()) return std::nullopt;
  return v->get<bool>();
}

std::vector<double> json_numbers(const std::string& json, const std::string& key) {
  std::vector<double> out;
  const auto v = member(json, key);
  if (!v || !v->is_array()) return out;
  for (const auto& item : *v) {
    if (item.is_number())
      out.push_back(item.get<double>());
    else if (item.is_null())
      out.push_back(std::numeric_limits<double>::quiet_NaN());
    else
      throw std::runtime_error("\"" + key + "\" holds " + item.dump() + ", not a number, in:\n" + json);
  }
  return out;
}

std::optional<double> json_member_number(const std::string& json, const std::string& key, const std::string& field) {
  const auto v = member(json, key);
  if (!v || !v->is_object()) return std::nullopt;
  const auto it = v->find(field);
  if (it == v->end() || !it->is_number()) return std::nullopt;
  return it->get<double>();
}

}  // namespace kart::test
