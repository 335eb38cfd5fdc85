// The lvi_sim binary: --help, one-line errors with exit status 2, the summary JSON on stdout,
// the output directory, and the scheme sweep.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

namespace fs = std::filesystem;

struct Output {
  int status = -1;
  std::string out, err;
};

// Runs lvi_sim with `args` (a shell word list) and captures stdout, stderr and the exit status.
Output Sim(const std::string& args) {
  const fs::path err = fs::temp_directory_path() / ("lvi_sim_cli_err_" + std::to_string(::getpid()));
  const std::string cmd = std::string("'") + LVI_SIM_BIN + "' " + args + " 2>'" + err.string() + "'";
  Output o;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (p == nullptr) return o;
  char buf[4096];
  size_t k;
  while ((k = std::fread(buf, 1, sizeof buf, p)) > 0) o.out.append(buf, k);
  const int st = ::pclose(p);
  o.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  o.err = ss.str();
  fs::remove(err);
  return o;
}

int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

TEST(LviSimCli, HelpListsTheFlags) {
  const Output o = Sim("--help");
  EXPECT_EQ(o.status, 0);
  for (const char* f : {"--scenario", "--scheme", "--rate", "--out", "--json", "--quiet", "--all-schemes",
                        "--transport", "--until"}) {
    EXPECT_NE(o.out.find(f), std::string::npos) << f;
  }
}

TEST(LviSimCli, BadInputIsOneLineAndExitStatusTwo) {
  for (const char* args : {"--scheme nope", "--bogus", "--rate -3", "--rate abc", "--scenario /no/such.toml",
                           "--transport udp", "--until -1", "--scheme mtn --all-schemes"}) {
    const Output o = Sim(std::string(args) + " --quiet");
    EXPECT_EQ(o.status, 2) << args;
    EXPECT_EQ(Lines(o.err), 1) << args << ": " << o.err;
    EXPECT_EQ(o.err.rfind("lvi_sim: ", 0), 0u) << args << ": " << o.err;
    EXPECT_TRUE(o.out.empty()) << args;
  }
}

TEST(LviSimCli, BadScenarioFileIsOneLineAndExitStatusTwo) {
  const fs::path f = fs::temp_directory_path() / ("lvi_sim_cli_bad_" + std::to_string(::getpid()) + ".toml");
  std::ofstream(f) << "name = \"x\"\nduration = \"ten\"\n";
  const Output o = Sim("--quiet --scenario '" + f.string() + "'");
  fs::remove(f);
  EXPECT_EQ(o.status, 2);
  EXPECT_EQ(Lines(o.err), 1) << o.err;
}

TEST(LviSimCli, JsonSummaryAndOutputDirectory) {
  const fs::path dir = fs::temp_directory_path() / ("lvi_sim_cli_out_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const Output o = Sim("--scheme mvn --until 0.5 --json --out '" + dir.string() + "'");
  EXPECT_EQ(o.status, 0) << o.err;
  const nlohmann::json j = nlohmann::json::parse(o.out);
  EXPECT_EQ(j["mode"], "sim");
  EXPECT_EQ(j["scheme"], "mvn");
  EXPECT_EQ(j["ticks"].get<int>(), 500);
  EXPECT_TRUE(fs::exists(dir / "summary.json"));
  EXPECT_TRUE(fs::exists(dir / "events.lcmlog"));
  ASSERT_TRUE(fs::exists(dir / "ticks.csv"));
  std::ifstream csv(dir / "ticks.csv");
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 1 + 500);  // header + one row per tick
  std::ifstream sj(dir / "summary.json");
  const nlohmann::json file = nlohmann::json::parse(sj);
  EXPECT_EQ(file["ticks"], j["ticks"]);
  // Progress once per simulated second: none for 0.5 s.
  EXPECT_EQ(o.err.find("t=1.000"), std::string::npos);
  fs::remove_all(dir);
}

TEST(LviSimCli, ProgressOncePerSimulatedSecondUnlessQuiet) {
  const Output loud = Sim("--scheme mvn --until 2");
  EXPECT_EQ(loud.status, 0);
  EXPECT_EQ(Lines(loud.err), 2) << loud.err;
  const Output quiet = Sim("--scheme mvn --until 2 --quiet");
  EXPECT_EQ(quiet.status, 0);
  EXPECT_TRUE(quiet.err.empty()) << quiet.err;
  EXPECT_EQ(Lines(quiet.out), 1);
}

TEST(LviSimCli, AllSchemesPrintsOneLinePerScheme) {
  const Output o = Sim("--all-schemes --until 0.2 --quiet --json");
  EXPECT_EQ(Lines(o.out), 8) << o.out;
  std::istringstream in(o.out);
  int n = 0;
  for (std::string line; std::getline(in, line); ++n) {
    const nlohmann::json j = nlohmann::json::parse(line);
    EXPECT_EQ(j["ticks"].get<int>(), 200) << line;
  }
  EXPECT_EQ(n, 8);
}

}  // namespace
