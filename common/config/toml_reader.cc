#include "common/config/toml_reader.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <utility>

namespace lvi::config {

TomlReader::TomlReader(std::string kind, std::string label, Thrower thrower)
    : kind_(std::move(kind)), label_(std::move(label)), thrower_(thrower) {}

void TomlReader::Throw(const std::string& message) const {
  if (thrower_ != nullptr) thrower_(message);
  throw TomlError(message);
}

toml::table TomlReader::Parse(const std::string& text) const {
  try {
    return toml::parse(text, label_);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << kind_ << " " << label_ << ": TOML syntax error at line " << e.source().begin.line << ": "
       << e.description();
    Throw(os.str());
  }
}

toml::table TomlReader::ParseFile(const std::string& path) const {
  std::ifstream in(path, std::ios::binary);
  if (!in) Throw(kind_ + " " + label_ + ": cannot open file");
  std::ostringstream os;
  os << in.rdbuf();
  if (in.bad()) Throw(kind_ + " " + label_ + ": cannot open file");
  return Parse(os.str());
}

std::string TomlReader::Where(const std::string& key) const {
  return kind_ + " " + label_ + ": key '" + key + "'";
}

void TomlReader::Fail(const std::string& key, const std::string& what) const {
  Throw(Where(key) + ": " + what);
}

void TomlReader::Unknown(const std::string& key, const std::string& expected) const {
  Fail(key, expected.empty() ? std::string("unknown key") : "unknown key (expected " + expected + ")");
}

std::string TomlReader::TypeName(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: return "string";
    case toml::node_type::integer: return "integer";
    case toml::node_type::floating_point: return "float";
    case toml::node_type::boolean: return "boolean";
    case toml::node_type::array: return "array";
    case toml::node_type::table: return "table";
    default: return "date/time";
  }
}

std::string TomlReader::Format(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

double TomlReader::Number(const toml::node& node, const std::string& key) const {
  double v = 0.0;
  if (auto i = node.as_integer()) {
    v = static_cast<double>(i->get());
  } else if (auto f = node.as_floating_point()) {
    v = f->get();
  } else {
    Fail(key, "expected a number, got " + TypeName(node));
  }
  if (!std::isfinite(v)) Fail(key, "expected a finite number, got " + Format(v));
  return v;
}

void TomlReader::RequirePositive(double v, const std::string& key) const {
  if (!(v > 0.0)) Fail(key, "expected a value > 0, got " + Format(v));
}

void TomlReader::RequireNonNegative(double v, const std::string& key) const {
  if (!(v >= 0.0)) Fail(key, "expected a value >= 0, got " + Format(v));
}

double TomlReader::Positive(const toml::node& node, const std::string& key) const {
  const double v = Number(node, key);
  RequirePositive(v, key);
  return v;
}

double TomlReader::NonNegative(const toml::node& node, const std::string& key) const {
  const double v = Number(node, key);
  RequireNonNegative(v, key);
  return v;
}

int64_t TomlReader::Integer(const toml::node& node, const std::string& key, int64_t lo,
                            int64_t hi) const {
  auto i = node.as_integer();
  if (!i) Fail(key, "expected an integer, got " + TypeName(node));
  const int64_t v = i->get();
  if (v < lo || v > hi) {
    Fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                  "], got " + std::to_string(v));
  }
  return v;
}

bool TomlReader::Bool(const toml::node& node, const std::string& key) const {
  auto b = node.as_boolean();
  if (!b) Fail(key, "expected a boolean, got " + TypeName(node));
  return b->get();
}

std::string TomlReader::String(const toml::node& node, const std::string& key) const {
  auto s = node.as_string();
  if (!s) Fail(key, "expected a string, got " + TypeName(node));
  return s->get();
}

std::vector<double> TomlReader::Numbers(const toml::node& node, const std::string& key) const {
  auto a = node.as_array();
  if (!a) Fail(key, "expected an array of numbers, got " + TypeName(node));
  std::vector<double> out;
  out.reserve(a->size());
  for (size_t i = 0; i < a->size(); ++i) {
    out.push_back(Number((*a)[i], key + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::vector<double> TomlReader::NumberOrNumbers(const toml::node& node, const std::string& key) const {
  if (node.is_array()) {
    auto v = Numbers(node, key);
    if (v.empty()) Fail(key, "expected at least one number, got an empty array");
    return v;
  }
  return {Number(node, key)};
}

const toml::table& TomlReader::Table(const toml::node& node, const std::string& key) const {
  auto t = node.as_table();
  if (!t) Fail(key, "expected a table, got " + TypeName(node));
  return *t;
}

}  // namespace lvi::config
