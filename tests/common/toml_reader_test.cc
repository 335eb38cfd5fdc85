// common/config/toml_reader: typed getters name the key and what was found, unknown keys are
// errors, syntax errors give the line, and every error reaches the caller's exception type.
#include "common/config/toml_reader.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace {

using lvi::config::TomlReader;

struct MyError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
[[noreturn]] void ThrowMine(const std::string& m) { throw MyError(m); }

// The message of the MyError that f throws ("" if none).
template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const MyError& e) {
    return e.what();
  }
  return "";
}

TEST(TomlReader, GettersReadValuesAndNameKeyAndTypeOnError) {
  const TomlReader r("kind", "f.toml", ThrowMine);
  const toml::table t = r.Parse("a = 2\nb = 1.5\nc = true\ns = \"x\"\nv = [1, 2.5]\n[tab]\n");
  EXPECT_EQ(r.Number(*t.get("a"), "a"), 2.0);
  EXPECT_EQ(r.Positive(*t.get("b"), "b"), 1.5);
  EXPECT_TRUE(r.Bool(*t.get("c"), "c"));
  EXPECT_EQ(r.String(*t.get("s"), "s"), "x");
  EXPECT_EQ(r.Numbers(*t.get("v"), "v"), (std::vector<double>{1.0, 2.5}));
  EXPECT_EQ(r.NumberOrNumbers(*t.get("a"), "a"), (std::vector<double>{2.0}));
  EXPECT_EQ(r.Integer(*t.get("a"), "a", 0, 5), 2);
  EXPECT_EQ(ErrorOf([&] { r.Number(*t.get("s"), "s"); }), "kind f.toml: key 's': expected a number, got string");
  EXPECT_EQ(ErrorOf([&] { r.Bool(*t.get("a"), "a"); }), "kind f.toml: key 'a': expected a boolean, got integer");
  EXPECT_EQ(ErrorOf([&] { r.String(*t.get("v"), "v"); }), "kind f.toml: key 'v': expected a string, got array");
  EXPECT_EQ(ErrorOf([&] { r.Table(*t.get("b"), "b"); }), "kind f.toml: key 'b': expected a table, got float");
  EXPECT_EQ(ErrorOf([&] { r.Integer(*t.get("b"), "b", 0, 5); }), "kind f.toml: key 'b': expected an integer, got float");
  EXPECT_EQ(ErrorOf([&] { r.Integer(*t.get("a"), "a", 3, 5); }), "kind f.toml: key 'a': expected an integer in [3, 5], got 2");
  EXPECT_EQ(ErrorOf([&] { r.Integer(*t.get("a"), "a", 0, 1); }), "kind f.toml: key 'a': expected an integer in [0, 1], got 2");
  EXPECT_EQ(ErrorOf([&] { r.Numbers(*t.get("a"), "a"); }), "kind f.toml: key 'a': expected an array of numbers, got integer");
}

TEST(TomlReader, RangeChecksAndNonFiniteNumbers) {
  const TomlReader r("kind", "f.toml", ThrowMine);
  const toml::table t = r.Parse("neg = -1\nzero = 0\ninf = inf\nnan = nan\nv = [1, \"a\"]\ne = []\n");
  EXPECT_EQ(ErrorOf([&] { r.Positive(*t.get("zero"), "zero"); }), "kind f.toml: key 'zero': expected a value > 0, got 0");
  EXPECT_EQ(r.NonNegative(*t.get("zero"), "zero"), 0.0);
  EXPECT_EQ(ErrorOf([&] { r.NonNegative(*t.get("neg"), "neg"); }), "kind f.toml: key 'neg': expected a value >= 0, got -1");
  EXPECT_EQ(ErrorOf([&] { r.Number(*t.get("inf"), "inf"); }), "kind f.toml: key 'inf': expected a finite number, got inf");
  EXPECT_NE(ErrorOf([&] { r.Number(*t.get("nan"), "nan"); }), "");
  EXPECT_EQ(ErrorOf([&] { r.Numbers(*t.get("v"), "v"); }), "kind f.toml: key 'v[1]': expected a number, got string");
  EXPECT_EQ(ErrorOf([&] { r.NumberOrNumbers(*t.get("e"), "e"); }),
            "kind f.toml: key 'e': expected at least one number, got an empty array");
}

TEST(TomlReader, UnknownKeysSyntaxErrorsAndMissingFiles) {
  const TomlReader r("kind", "f.toml", ThrowMine);
  EXPECT_EQ(ErrorOf([&] { r.Unknown("x.y"); }), "kind f.toml: key 'x.y': unknown key");
  EXPECT_EQ(ErrorOf([&] { r.Unknown("z", "a, b"); }), "kind f.toml: key 'z': unknown key (expected a, b)");
  const std::string syntax = ErrorOf([&] { r.Parse("a = 1\nb = = 2\n"); });
  EXPECT_EQ(syntax.rfind("kind f.toml: TOML syntax error at line 2: ", 0), 0u) << syntax;
  EXPECT_EQ(syntax.find('\n'), std::string::npos) << syntax;
  EXPECT_EQ(ErrorOf([&] { r.ParseFile("/nonexistent/dir/f.toml"); }), "kind f.toml: cannot open file");
}

TEST(TomlReader, WithoutAThrowerErrorsAreTomlError) {
  const TomlReader r("kind", "f.toml");
  EXPECT_THROW(r.Parse("= 1"), lvi::config::TomlError);
  EXPECT_THROW(r.Unknown("k"), lvi::config::TomlError);
}

TEST(TomlReader, ParseFileReadsTheFile) {
  const std::string path = ::testing::TempDir() + "/lvi_toml_reader_test.toml";
  {
    std::ofstream out(path);
    out << "k = 7\n";
  }
  const TomlReader r("kind", "lvi_toml_reader_test.toml", ThrowMine);
  const toml::table t = r.ParseFile(path);
  EXPECT_EQ(r.Integer(*t.get("k"), "k", 0, 10), 7);
  std::remove(path.c_str());
}

}  // namespace
