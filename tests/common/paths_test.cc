// common/paths: the data directory is found relative to an executable (installed and build-tree
// layouts) or from $LVI_DATA_DIR, and scenario names resolve inside it.
#include "common/paths/paths.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace fs = std::filesystem;
using lvi::paths::FindDataDir;

namespace {

class PathsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("lvi_paths_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }
  // A data directory at dir: models/ and scenarios/.
  static void MakeData(const fs::path& dir) {
    fs::create_directories(dir / "models");
    fs::create_directories(dir / "scenarios");
  }
  fs::path root_;
};

TEST_F(PathsTest, InstalledLayoutBinBesideShare) {
  MakeData(root_ / "prefix/share/lvictl");
  fs::create_directories(root_ / "prefix/bin");
  EXPECT_EQ(FindDataDir(nullptr, (root_ / "prefix/bin").string()),
            fs::canonical(root_ / "prefix/share/lvictl").string());
}

TEST_F(PathsTest, BuildTreeLayoutFoundFromADeeperDirectory) {
  // <build>/share/lvictl is a link to a source tree; the binary sits three levels down.
  MakeData(root_ / "src");
  fs::create_directories(root_ / "build/share");
  fs::create_directory_symlink(root_ / "src", root_ / "build/share/lvictl");
  fs::create_directories(root_ / "build/tools/x");
  EXPECT_EQ(FindDataDir(nullptr, (root_ / "build/tools/x").string()),
            fs::canonical(root_ / "src").string());  // canonical: the link resolved
}

TEST_F(PathsTest, IncompleteOrMissingDataDirIsNotFound) {
  fs::create_directories(root_ / "prefix/share/lvictl/models");  // no scenarios/
  fs::create_directories(root_ / "prefix/bin");
  EXPECT_EQ(FindDataDir(nullptr, (root_ / "prefix/bin").string()), "");
  EXPECT_EQ(FindDataDir(nullptr, ""), "");
}

TEST_F(PathsTest, EnvironmentOverridesTheExecutable) {
  MakeData(root_ / "prefix/share/lvictl");
  fs::create_directories(root_ / "prefix/bin");
  MakeData(root_ / "elsewhere");
  const std::string env = (root_ / "elsewhere").string();
  EXPECT_EQ(FindDataDir(env.c_str(), (root_ / "prefix/bin").string()),
            fs::canonical(root_ / "elsewhere").string());
  // An $LVI_DATA_DIR without models/ and scenarios/ is no data directory; an empty one is unset.
  const std::string bad = (root_ / "prefix").string();
  EXPECT_EQ(FindDataDir(bad.c_str(), (root_ / "prefix/bin").string()), "");
  EXPECT_EQ(FindDataDir("", (root_ / "prefix/bin").string()),
            fs::canonical(root_ / "prefix/share/lvictl").string());
}

// This test binary lives in the build tree: its data directory is the source tree (through
// <build>/share/lvictl), so the shipped scenarios and the PUMA560 URDF resolve by name.
TEST(PathsBuildTree, ScenarioNamesAndDefaultUrdfResolve) {
  ASSERT_FALSE(lvi::paths::DataDir().empty());
  EXPECT_TRUE(fs::equivalent(lvi::paths::DataDir(), LVI_SOURCE_DIR));
  EXPECT_TRUE(fs::equivalent(lvi::paths::DefaultUrdf(), LVI_DEFAULT_URDF));
  const std::string paper = std::string(LVI_SOURCE_DIR) + "/scenarios/paper.toml";
  EXPECT_TRUE(fs::equivalent(lvi::paths::ResolveScenario("paper"), paper));
  EXPECT_TRUE(fs::equivalent(lvi::paths::ResolveScenario("paper.toml"), paper));
  EXPECT_TRUE(fs::equivalent(lvi::paths::ResolveScenario("scenarios/paper.toml"), paper));
  EXPECT_EQ(lvi::paths::ResolveScenario("no_such_scenario"), "no_such_scenario");
  EXPECT_EQ(lvi::paths::ResolveData("/abs/x.urdf"), "/abs/x.urdf");
}

}  // namespace
