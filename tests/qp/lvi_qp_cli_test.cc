// The lvi_qp CLI: good input, batch, and each bad-input case -> exit status 2 with one line.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

struct CliRun {
  int status;
  std::string out, err;
};

CliRun RunCli(const std::string& args, const std::string& stdin_text = "") {
  // ctest runs each test as its own process, in parallel: the files carry the pid.
  const std::string base = ::testing::TempDir() + "lvi_qp_cli_" + std::to_string(::getpid());
  const std::string in = base + "_in.json", out = base + "_out.txt", err = base + "_err.txt";
  std::ofstream(in) << stdin_text;
  const std::string cmd = std::string(LVI_QP_BIN) + " " + args + " < " + in + " > " + out +
                          " 2> " + err;
  const int rc = std::system(cmd.c_str());
  auto slurp = [](const std::string& p) {
    std::ifstream f(p);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  CliRun r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, slurp(out), slurp(err)};
  std::remove(in.c_str());
  std::remove(out.c_str());
  std::remove(err.c_str());
  return r;
}

int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

const char* kGood =
    R"({"W": [[2, 0], [0, 1]], "b": [0, 0], "J": [[1, 1]], "d": [1], "lower": [-1, -1],
        "upper": [1, 1]})";

TEST(LviQpCliTest, SolvesOneQpFromStdin) {
  const CliRun r = RunCli("", kGood);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "solved");
  // min x1^2 + x2^2/2 s.t. x1 + x2 = 1: x = (1/3, 2/3), y = 2/3.
  EXPECT_NEAR(j["x"][0].get<double>(), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(j["x"][1].get<double>(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(j["y"][0].get<double>(), 2.0 / 3.0, 1e-12);
  EXPECT_LE(j["kkt_residual"].get<double>(), 1e-9);
  EXPECT_GE(j["iterations"].get<int>(), 1);
  EXPECT_TRUE(j.contains("solve_us"));
}

TEST(LviQpCliTest, SolvesFileWithActiveBound) {
  const std::string path = ::testing::TempDir() + "/qp_file.json";
  std::ofstream(path) << R"({"W": [[1, 0], [0, 1]], "b": [0, 0], "J": [[1, 1]], "d": [1.5],
                            "lower": [-1, -1], "upper": [0.5, 2]})";
  const CliRun r = RunCli(path);
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["x"][0].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(j["x"][1].get<double>(), 1.0, 1e-12);
}

TEST(LviQpCliTest, BatchWarmStartsOneLinePerQp) {
  const std::string path = ::testing::TempDir() + "/qp_batch.jsonl";
  {
    std::ofstream f(path);
    for (int k = 0; k < 5; ++k)
      f << R"({"W": [[2, 0], [0, 1]], "b": [0, 0], "J": [[1, 1]], "d": [)" << 0.1 * k
        << R"(], "lower": [-1, -1], "upper": [1, 1]})" << "\n";
  }
  const CliRun r = RunCli("--batch " + path);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(Lines(r.out), 5);
  std::istringstream lines(r.out);
  std::string line;
  int k = 0;
  while (std::getline(lines, line)) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["status"], "solved");
    EXPECT_NEAR(j["x"][0].get<double>(), 0.1 * k / 3.0, 1e-12);
    ++k;
  }
}

TEST(LviQpCliTest, Help) {
  const CliRun r = RunCli("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--batch"), std::string::npos);
}

TEST(LviQpCliTest, EachBadInputIsOneLineAndExit2) {
  const char* cases[] = {
      "{not json",
      R"([1, 2])",
      R"({"W": [[1, 0], [0, 1]], "b": [0, 0], "J": [[1, 1]], "d": [1], "lower": [-1, -1]})",
      R"({"W": [[1, 0], [0, 1]], "b": [0, 0, 0], "J": [[1, 1]], "d": [1], "lower": [-1, -1], "upper": [1, 1]})",
      R"({"W": [[1, 0], [0, 1]], "b": [0, 0], "J": [[1, 1, 1]], "d": [1], "lower": [-1, -1], "upper": [1, 1]})",
      R"({"W": [[1, 0.5], [0, 1]], "b": [0, 0], "J": [[1, 1]], "d": [1], "lower": [-1, -1], "upper": [1, 1]})",
      R"({"W": [[1, 2], [2, 1]], "b": [0, 0], "J": [[1, 1]], "d": [1], "lower": [-1, -1], "upper": [1, 1]})",
      R"({"W": [[1, 0], [0, 1]], "b": [0, "x"], "J": [[1, 1]], "d": [1], "lower": [-1, -1], "upper": [1, 1]})",
      "",
  };
  for (const char* c : cases) {
    const CliRun r = RunCli("", c);
    EXPECT_EQ(r.status, 2) << c;
    EXPECT_EQ(Lines(r.err), 1) << c << " -> " << r.err;
    EXPECT_TRUE(r.out.empty()) << c;
  }
  const CliRun missing = RunCli("/nonexistent/qp.json");
  EXPECT_EQ(missing.status, 2);
  EXPECT_EQ(Lines(missing.err), 1);
  const CliRun flag = RunCli("--no-such-flag");
  EXPECT_EQ(flag.status, 2);
  EXPECT_EQ(Lines(flag.err), 1);
  // A bad line in a batch: exit 2, the line number in the message.
  const std::string path = ::testing::TempDir() + "/qp_bad_batch.jsonl";
  std::ofstream(path) << kGood << "\n" << "{oops\n";
  std::string good(kGood);
  for (char& ch : good)
    if (ch == '\n') ch = ' ';
  std::ofstream(path) << good << "\n{oops\n";
  const CliRun batch = RunCli("--batch " + path);
  EXPECT_EQ(batch.status, 2);
  EXPECT_EQ(Lines(batch.err), 1);
  EXPECT_NE(batch.err.find(":2"), std::string::npos) << batch.err;
}

// Optional inequality rows: min x1^2 + x2^2/2 s.t. x1 + x2 = 1 has x = (1/3, 2/3); the row
// x1 >= 0.5 (one-sided: a_upper null) moves it to x = (0.5, 0.5) with lambda = 1 - 1/2 = 0.5
// (stationarity: 2 x1 - y - lambda = 0, x2 - y = 0 -> y = 0.5, lambda = 0.5); an inactive row
// x2 <= 5 changes nothing and has lambda = 0.
TEST(LviQpCliTest, SolvesInequalityRows) {
  const CliRun r = RunCli("",
      R"({"W": [[2, 0], [0, 1]], "b": [0, 0], "J": [[1, 1]], "d": [1], "lower": [-1, -1],
          "upper": [1, 1], "A": [[1, 0], [0, 1]], "a_lower": [0.5, null], "a_upper": [null, 5]})");
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["status"], "solved");
  EXPECT_NEAR(j["x"][0].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(j["x"][1].get<double>(), 0.5, 1e-12);
  EXPECT_NEAR(j["lambda"][0].get<double>(), 0.5, 1e-9);
  EXPECT_NEAR(j["lambda"][1].get<double>(), 0.0, 1e-12);
  // Today's JSON (no rows) keeps working, with an empty lambda.
  const CliRun plain = RunCli("", kGood);
  ASSERT_EQ(plain.status, 0) << plain.err;
  EXPECT_TRUE(nlohmann::json::parse(plain.out)["lambda"].empty());
}

// An unknown key (a typo such as "uper", or rows under another name) is an error, not ignored;
// so are incomplete rows and rows of the wrong width.
TEST(LviQpCliTest, UnknownKeyAndBadRowsAreErrors) {
  const char* cases[] = {
      R"({"W": [[1, 0], [0, 1]], "b": [0, 0], "J": [[1, 1]], "d": [1], "lower": [-1, -1], "upper": [1, 1], "uper": [1, 1]})",
      R"({"W": [[1, 0], [0, 1]], "b": [0, 0], "J": [[1, 1]], "d": [1], "lower": [-1, -1], "upper": [1, 1], "A": [[1, 0]]})",
      R"({"W": [[1, 0], [0, 1]], "b": [0, 0], "J": [[1, 1]], "d": [1], "lower": [-1, -1], "upper": [1, 1], "A": [[1, 0, 0]], "a_lower": [0], "a_upper": [1]})",
      R"({"W": [[1, 0], [0, 1]], "b": [0, 0], "J": [[1, 1]], "d": [1], "lower": [-1, -1], "upper": [1, 1], "A": [[1, 0]], "a_lower": [0, 1], "a_upper": [1]})",
  };
  for (const char* c : cases) {
    const CliRun r = RunCli("", c);
    EXPECT_EQ(r.status, 2) << c;
    EXPECT_EQ(Lines(r.err), 1) << c << " -> " << r.err;
    EXPECT_TRUE(r.out.empty()) << c;
  }
  const CliRun typo = RunCli("", cases[0]);
  EXPECT_NE(typo.err.find("unknown key \"uper\""), std::string::npos) << typo.err;
}

}  // namespace
