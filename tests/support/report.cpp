#include "report.hpp"

#include <fstream>
#include <regex>
#include <sstream>

namespace kart::test {

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

namespace {
std::optional<std::string> field(const std::string& json, const std::string& key, const char* value_pattern) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\": *" + value_pattern))) return std::nullopt;
  return m[1].str();
}
}  // namespace

std::optional<double> json_number(const std::string& json, const std::string& key) {
  const auto v = field(json, key, "(-?[0-9.eE+-]+)");
  if (!v) return std::nullopt;
  return std::stod(*v);
}

std::optional<std::string> json_text(const std::string& json, const std::string& key) {
  return field(json, key, "\"([^\"]*)\"");
}

std::optional<bool> json_bool(const std::string& json, const std::string& key) {
  const auto v = field(json, key, "(true|false)");
  if (!v) return std::nullopt;
  return *v == "true";
}

std::vector<double> json_numbers(const std::string& json, const std::string& key) {
  std::vector<double> out;
  const auto v = field(json, key, "\\[([^\\]]*)\\]");
  if (!v) return out;
  std::stringstream in(*v);
  for (std::string item; std::getline(in, item, ',');)
    if (item.find_first_not_of(" \t\n") != std::string::npos) out.push_back(std::stod(item));
  return out;
}

std::optional<double> json_member_number(const std::string& json, const std::string& key, const std::string& member) {
  const auto object = field(json, key, "\\{([^}]*)\\}");
  if (!object) return std::nullopt;
  return json_number(*object, member);
}

}  // namespace kart::test
