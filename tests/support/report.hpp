#pragma once
// Test support: read what a program wrote (a file as text) and the fields of the flat JSON reports the kart's
// tools write (`"key": value`). Used by the system tests that check `kart up` and `kart sim` reports.
#include <optional>
#include <string>
#include <vector>

namespace kart::test {

/// The whole file as text; empty when it cannot be read.
std::string read_file(const std::string& path);

/// The first `"key": number` in `json`; nullopt when there is none.
std::optional<double> json_number(const std::string& json, const std::string& key);
/// The first `"key": "text"` in `json`; nullopt when there is none.
std::optional<std::string> json_text(const std::string& json, const std::string& key);
/// The first `"key": true|false` in `json`; nullopt when there is none.
std::optional<bool> json_bool(const std::string& json, const std::string& key);
/// The numbers of the first `"key": [n, ...]` in `json`; empty when there is none.
std::vector<double> json_numbers(const std::string& json, const std::string& key);
/// `"key": {"field": number, ...}`: the field of the first object named key; nullopt when there is none.
std::optional<double> json_member_number(const std::string& json, const std::string& key, const std::string& field);

}  // namespace kart::test
