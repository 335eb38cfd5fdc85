// lvi::loop::CpuLatencyRequest (common/loop/cpu_latency.h), the CPU-latency request lvi_controller
// and lvi_plant hold in real time. Oracles: the bytes the holder wrote (a regular file stands in
// for the device: exactly the request as one native int32), the process's open descriptors
// (/proc/self/fd: one more while held, none left after), and the kernel itself (a read of
// /dev/cpu_dma_latency returns the least request of every holder, so while this one is held the
// effective value is at most ours whatever other processes hold; without root the device cannot be
// opened and nothing is held).
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "common/loop/cpu_latency.h"

namespace lvi::loop {
namespace {

int OpenFds() {
  int n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) ++n;
  return n;
}

std::string TempPath(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string(name) + "." + std::to_string(getpid()))).string();
}

TEST(CpuLatencyRequest, WritesTheRequestAsOneInt32AndClosesItsFdOnDestruction) {
  const std::string path = TempPath("lvi_cpu_latency_test");
  { std::ofstream(path, std::ios::trunc); }
  const int before = OpenFds();
  {
    const CpuLatencyRequest r(37, path.c_str());
    ASSERT_TRUE(r.held()) << r.error();
    EXPECT_EQ(r.us(), 37);
    EXPECT_EQ(r.error(), 0);
    EXPECT_EQ(OpenFds(), before + 1);  // the fd stays open while held
    ASSERT_EQ(std::filesystem::file_size(path), sizeof(int32_t));  // one int32, no text
    std::FILE* f = std::fopen(path.c_str(), "rb");
    ASSERT_NE(f, nullptr);
    int32_t v = -1;
    EXPECT_EQ(std::fread(&v, sizeof v, 1, f), 1u);
    std::fclose(f);
    EXPECT_EQ(v, 37);
  }
  EXPECT_EQ(OpenFds(), before);  // closed: the kernel drops the request
  std::remove(path.c_str());
}

TEST(CpuLatencyRequest, WithoutTheFileOrWithABadValueHoldsNothingAndLeaksNoFd) {
  const int before = OpenFds();
  const CpuLatencyRequest missing(0, "/nonexistent/cpu_dma_latency");
  EXPECT_FALSE(missing.held());
  EXPECT_EQ(missing.us(), -1);
  EXPECT_EQ(missing.error(), ENOENT);
  EXPECT_EQ(missing.RefusedWarning("lvi_x"), "lvi_x: warning: cannot hold a CPU-latency request of 0 us on "
                                             "/nonexistent/cpu_dma_latency (No such file or directory); idle CPUs "
                                             "may enter deep idle states");
  const std::string path = TempPath("lvi_cpu_latency_bad");
  { std::ofstream(path, std::ios::trunc); }
  for (const int32_t bad : {-1, kCpuLatencyMaxUs + 1}) {
    const CpuLatencyRequest r(bad, path.c_str());
    EXPECT_FALSE(r.held()) << bad;
    EXPECT_EQ(r.us(), -1);
    EXPECT_EQ(r.error(), EINVAL);
  }
  EXPECT_EQ(std::filesystem::file_size(path), 0u);  // nothing written
  std::remove(path.c_str());
  EXPECT_EQ(OpenFds(), before);
  EXPECT_EQ(ReadCpuLatencyUs("/nonexistent/cpu_dma_latency"), -1);
}

// The kernel's side: as root, the effective request is at most ours while it is held (other
// processes may hold lower ones, never raise it); not as root: the device refuses the open;
// without the device (a container's /dev): nothing held, ENOENT.
TEST(CpuLatencyRequest, TheKernelsEffectiveRequestIsAtMostOursWhileHeld) {
  struct stat st;
  const bool device = stat(kCpuLatencyDevice, &st) == 0;
  const int before = OpenFds();
  {
    const CpuLatencyRequest r(3);
    if (!device) {
      EXPECT_FALSE(r.held());
      EXPECT_EQ(r.error(), ENOENT);
      return;
    }
    if (geteuid() != 0) {
      EXPECT_FALSE(r.held());
      EXPECT_EQ(r.error(), EACCES);
      return;
    }
    ASSERT_TRUE(r.held()) << r.error();
    const int32_t effective = ReadCpuLatencyUs();
    EXPECT_GE(effective, 0);
    EXPECT_LE(effective, 3);
  }
  EXPECT_EQ(OpenFds(), before);
}

}  // namespace
}  // namespace lvi::loop
