#pragma once
// Test support: read what a program wrote (a file as text) and the fields of the JSON reports the kart's tools
// write, parsed as JSON (nlohmann::json). Used by the system tests that check `kart up` and `kart sim` reports.
// Each reader takes the report's text and a top-level key. Text that is empty (no report was written) has no
// keys; text that is not a JSON object throws std::runtime_error with the parser's message and the text, which
// a test reports as its failure.
#include <optional>
#include <string>
#include <vector>

namespace kart::test {

/// The whole file as text; empty when it cannot be read.
std::string read_file(const std::string& path);

/// The number at `key`; nullopt when there is none (missing, null or not a number).
std::optional<double> json_number(const std::string& json, const std::string& key);
/// The string at `key`; nullopt when there is none.
std::optional<std::string> json_text(const std::string& json, const std::string& key);
/// The boolean at `key`; nullopt when there is none.
std::optional<bool> json_bool(const std::string& json, const std::string& key);
/// The numbers of the array at `key` (NaN for a null, the report's non-finite number); empty when there is none.
/// Throws std::runtime_error when the array holds anything else.
std::vector<double> json_numbers(const std::string& json, const std::string& key);
/// `"key": {"field": number, ...}`: the number at `field` of the object at `key`; nullopt when there is none.
std::optional<double> json_member_number(const std::string& json, const std::string& key, const std::string& field);

}  // namespace kart::test
