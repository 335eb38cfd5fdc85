#pragma once
// The one TOML reader of the configuration files (scenario files, lvi_plant's config): parsing
// (toml++), typed getters with range checks, unknown-key errors, and one-line messages
//
//   "<kind> <label>: key '<key>': <problem>"      e.g.
//   "scenario paper.toml: key 'gains.task_kp': expected a number, got string"
//   "config plant.toml: key 'plant.dt': expected a value > 0, got -1"
//   "<kind> <label>: TOML syntax error at line <n>: <toml++'s description>"
//   "<kind> <label>: cannot open file"
//
// kind names the file's role ("scenario", "config"); label names the file. Every error is thrown
// through the reader's thrower (so each caller keeps its own exception type, e.g. ScenarioError,
// plant::ConfigError); without one, as TomlError.

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace lvi::config {

class TomlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class TomlReader {
 public:
  // Throws its argument as the caller's exception type; it must not return.
  using Thrower = void (*)(const std::string& message);

  TomlReader(std::string kind, std::string label, Thrower thrower = nullptr);

  const std::string& label() const { return label_; }

  // The text parsed as TOML; a syntax error fails with its line.
  toml::table Parse(const std::string& text) const;
  // The file read and parsed; a missing or unreadable file fails with "cannot open file".
  toml::table ParseFile(const std::string& path) const;

  // "<kind> <label>: key '<key>': <what>".
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;
  // "<kind> <label>: key '<key>': unknown key" [+ " (expected <expected>)"].
  [[noreturn]] void Unknown(const std::string& key, const std::string& expected = "") const;
  // "<kind> <label>: key '<key>'" (for messages built elsewhere).
  std::string Where(const std::string& key) const;

  double Number(const toml::node& node, const std::string& key) const;       // finite
  double Positive(const toml::node& node, const std::string& key) const;     // finite, > 0
  double NonNegative(const toml::node& node, const std::string& key) const;  // finite, >= 0
  int64_t Integer(const toml::node& node, const std::string& key, int64_t lo, int64_t hi) const;
  bool Bool(const toml::node& node, const std::string& key) const;
  std::string String(const toml::node& node, const std::string& key) const;
  // An array of finite numbers (elements named key[i] in errors); may be empty.
  std::vector<double> Numbers(const toml::node& node, const std::string& key) const;
  // One number or a non-empty array of numbers.
  std::vector<double> NumberOrNumbers(const toml::node& node, const std::string& key) const;
  const toml::table& Table(const toml::node& node, const std::string& key) const;

  void RequirePositive(double v, const std::string& key) const;     // "expected a value > 0, got v"
  void RequireNonNegative(double v, const std::string& key) const;  // "expected a value >= 0, got v"

  static std::string TypeName(const toml::node& node);  // "string", "integer", "float", ...
  static std::string Format(double v);                  // as an ostream prints it

 private:
  [[noreturn]] void Throw(const std::string& message) const;

  std::string kind_;
  std::string label_;
  Thrower thrower_;
};

}  // namespace lvi::config
