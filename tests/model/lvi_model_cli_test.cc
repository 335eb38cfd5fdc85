// The lvi_model binary: parseable JSON on good input, exit 2 and one stderr line on bad.
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

struct Result {
  int status = -1;
  std::string out;
  std::string err;
};

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Runs the binary with `args` (shell-quoted by the caller), capturing stdout and stderr.
Result RunCli(const std::string& args) {
  static int counter = 0;
  const std::filesystem::path dir = std::filesystem::temp_directory_path();
  const std::string base =
      (dir / ("lvi_model_cli_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++)))
          .string();
  const std::string cmd =
      std::string("'") + LVI_MODEL_BIN + "' " + args + " >" + base + ".out 2>" + base + ".err";
  const int raw = std::system(cmd.c_str());
  Result r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = ReadFile(base + ".out");
  r.err = ReadFile(base + ".err");
  std::filesystem::remove(base + ".out");
  std::filesystem::remove(base + ".err");
  return r;
}

int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

void ExpectOneLineError(const Result& r, const std::string& part) {
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(part), std::string::npos) << r.err;
}

TEST(LviModelCli, DefaultsGiveThePumaAtZero) {
  const Result r = RunCli("");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");
  EXPECT_EQ(Lines(r.out), 1);
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key : {"p", "J", "Jdot_qd", "H", "c", "g", "cond_H"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_NEAR(j["p"][0].get<double>(), 0.4521, 1e-9);
  EXPECT_NEAR(j["p"][1].get<double>(), -0.15005, 1e-9);
  EXPECT_NEAR(j["p"][2].get<double>(), 1.10363, 1e-9);
  EXPECT_NEAR(j["g"][1].get<double>(), 37.483667, 1e-6);
  EXPECT_NEAR(j["H"][0][0].get<double>(), 3.961126, 1e-6);
  EXPECT_NEAR(j["cond_H"].get<double>(), 26.548, 5e-4);
  EXPECT_EQ(j["J"].size(), 3u);
  EXPECT_EQ(j["J"][0].size(), 6u);
  EXPECT_EQ(j["H"].size(), 6u);
}

TEST(LviModelCli, GeneralStateAndFrame) {
  const Result r = RunCli(
      "--urdf '" LVI_DEFAULT_URDF "' --frame wrist_center --q 0.1,0.7,-2.2,0.3,0.5,-0.4 "
      "--qd=0.3,-0.2,0.4,0.5,-0.6,0.7");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["p"][0].get<double>(), 0.773584, 1e-6);
  EXPECT_NEAR(j["c"][0].get<double>(), 0.097674, 1e-6);
  EXPECT_NEAR(j["H"][1][2].get<double>(), 0.667349, 1e-6);
  EXPECT_NEAR(j["J"][2][1].get<double>(), 0.762413, 1e-6);
  EXPECT_EQ(j["J"][0][4].get<double>(), 0.0);

  const Result t = RunCli("--frame tool0 --q=0.1,0.7,-2.2,0.3,0.5,-0.4");
  ASSERT_EQ(t.status, 0) << t.err;
  const nlohmann::json jt = nlohmann::json::parse(t.out);
  EXPECT_NE(jt["J"][0][3].get<double>(), 0.0);
}

// Any link of the Panda as --frame: R is a rotation, J_pose is 6 x 7 with J as its first three
// rows, and the angular rows of panda_link4 (body 4 of 7) are the base-frame axes of joints 1-4
// and zero beyond: at q = 0, joint 1's axis is the base z axis.
TEST(LviModelCli, PandaFrameRotationAndPoseJacobian) {
  const std::string urdf = LVI_SOURCE_DIR "/models/panda/panda.urdf";
  const Result r = RunCli("--urdf '" + urdf + "' --frame panda_link4 --q=0.3,-0.4,0.2,-2.0,0.1,1.5,0.7");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["nq"].get<int>(), 7);
  ASSERT_EQ(j["R"].size(), 3u);
  ASSERT_EQ(j["J_pose"].size(), 6u);
  ASSERT_EQ(j["J_pose"][0].size(), 7u);
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      double dot = 0.0;  // (R' R)(a, b)
      for (int k = 0; k < 3; ++k) dot += j["R"][k][a].get<double>() * j["R"][k][b].get<double>();
      EXPECT_NEAR(dot, a == b ? 1.0 : 0.0, 1e-14);
    }
  }
  for (int row = 0; row < 3; ++row)
    for (int c = 0; c < 7; ++c)
      EXPECT_EQ(j["J_pose"][row][c].get<double>(), j["J"][row][c].get<double>());
  for (int row = 3; row < 6; ++row)
    for (int c = 4; c < 7; ++c) EXPECT_EQ(j["J_pose"][row][c].get<double>(), 0.0);
  EXPECT_EQ(j["J_pose"][3][0].get<double>(), 0.0);
  EXPECT_EQ(j["J_pose"][4][0].get<double>(), 0.0);
  EXPECT_EQ(j["J_pose"][5][0].get<double>(), 1.0);
  ExpectOneLineError(RunCli("--urdf '" + urdf + "' --frame panda_link9"), "unknown frame");
}

TEST(LviModelCli, HelpExitsZero) {
  const Result r = RunCli("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--urdf"), std::string::npos);
  EXPECT_NE(r.out.find("--qd"), std::string::npos);
}

TEST(LviModelCli, BadInputIsOneLineAndExitTwo) {
  ExpectOneLineError(RunCli("--q 1,2"), "expected 6 joint positions, got 2");
  ExpectOneLineError(RunCli("--qd 0,0,0,0,0,0,0"), "expected 6 joint velocities, got 7");
  ExpectOneLineError(RunCli("--q 1,a,3"), "bad element \"a\"");
  ExpectOneLineError(RunCli("--q nan,0,0,0,0,0"), "bad element \"nan\"");
  ExpectOneLineError(RunCli("--urdf /nonexistent.urdf"), "cannot open URDF file");
  ExpectOneLineError(RunCli("--frame nowhere"), "unknown frame \"nowhere\"");
  ExpectOneLineError(RunCli("--bogus"), "bogus");
  ExpectOneLineError(RunCli("--q"), "--q");
}

TEST(LviModelCli, MalformedUrdfIsOneLine) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("lvi_model_cli_bad_" + std::to_string(::getpid()) + ".urdf"))
                               .string();
  {
    std::ofstream f(path);
    f << "<robot name=\"x\">\n<link name=\"a\">\n";
  }
  ExpectOneLineError(RunCli("--urdf '" + path + "'"), "could not parse URDF");
  {
    std::ofstream f(path);
    f << "<robot name=\"x\"><link name=\"a\"/><link name=\"b\"/><joint name=\"j\" "
         "type=\"floating\"><parent link=\"a\"/><child link=\"b\"/></joint></robot>";
  }
  ExpectOneLineError(RunCli("--urdf '" + path + "'"), "unsupported joint type");
  std::filesystem::remove(path);
}

}  // namespace
