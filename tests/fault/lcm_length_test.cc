// The plant's command adapter against lying length fields (lcm-gen's decoder resizes the array
// to num_joints before it checks the buffer). In-process LCM (memq://), no network.
//
// Any single allocation above 64 MB in this binary throws std::bad_alloc instead of being
// served, so a regression shows up as a handler error (or a failed expectation), never as a
// 16 GB allocation on the test machine.
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "model/arm_model.h"
#include "lvi/channels.h"
#include "lvi/joint_command_t.hpp"
#include "lvi/wire_auth.h"
#include "lvi/wire_check.h"
#include "plant/bullet_plant.h"
#include "plant/command_filter.h"
#include "plant/plant_lcm.h"

namespace {
constexpr std::size_t kMaxAlloc = 64u << 20;
}  // namespace

void* operator new(std::size_t n) {
  if (n > kMaxAlloc) throw std::bad_alloc();
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace lvi::plant {
namespace {

class CommandLengthTest : public ::testing::Test {
 protected:
  CommandLengthTest()
      : model_(model::LoadUrdfFile(LVI_DEFAULT_URDF)), plant_(model_), filter_(model_.nq),
        lcm_("memq://") {}

  // A valid 6-joint command, encoded, with its num_joints field replaced, then signed with the
  // test's key: a key holder's own bug, which the layout check must still stop after the MAC.
  std::vector<uint8_t> WithLength(int32_t n) const {
    lvi::joint_command_t c{};
    c.utime = 0; c.seq = 0; c.state_seq = 0; c.session_id = 9; c.publish_wall_utime = 0;
    c.num_joints = 6;
    c.tau.assign(6, 1.0);
    std::vector<uint8_t> b(static_cast<std::size_t>(c.getEncodedSize()));
    c.encode(b.data(), 0, static_cast<int>(b.size()));
    const auto u = static_cast<uint32_t>(n);
    const size_t o = lvi::kJointCommandNumJointsOffset;
    b[o] = static_cast<uint8_t>(u >> 24); b[o + 1] = static_cast<uint8_t>(u >> 16);
    b[o + 2] = static_cast<uint8_t>(u >> 8); b[o + 3] = static_cast<uint8_t>(u);
    auth_.Sign(lvi::kCommandChannel, b.data(), static_cast<int>(b.size()));
    return b;
  }
  static wire::Key TestKey() {
    wire::Key k{};
    for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(i * 7 + 1);
    return k;
  }
  const wire::Authenticator auth_{TestKey()};

  model::Model model_;
  BulletPlant plant_;
  CommandFilter filter_;
  lcm::LCM lcm_;
};

TEST_F(CommandLengthTest, LyingLengthFieldsAreMalformedNotExceptions) {
  PlantLcmAdapter adapter(lcm_, plant_.nq(), filter_, auth_, lvi::kStateChannel, lvi::kCommandChannel, 1e300);
  const std::vector<int32_t> lengths = {-1, -6, 0x7fffffff, 1 << 26, 1000000, 7, 5, 0};
  for (int32_t n : lengths) {
    const std::vector<uint8_t> b = WithLength(n);
    lcm_.publish(lvi::kCommandChannel, b.data(), static_cast<unsigned>(b.size()));
    lcm_.handleTimeout(100);
  }
  const std::vector<uint8_t> good = WithLength(6);
  lcm_.publish(lvi::kCommandChannel, good.data(), static_cast<unsigned>(good.size()));
  lcm_.handleTimeout(100);
  EXPECT_EQ(adapter.counters().received, static_cast<int64_t>(lengths.size()) + 1);
  EXPECT_EQ(adapter.counters().handler_errors, 0);
  EXPECT_EQ(adapter.counters().malformed, static_cast<int64_t>(lengths.size()));
  EXPECT_EQ(filter_.counters().accepted, 1);
  EXPECT_EQ(filter_.tau()[0], 1.0);
}

TEST_F(CommandLengthTest, AWellFormedCommandOfAnotherJointCountIsAJointCountRejection) {
  PlantLcmAdapter adapter(lcm_, plant_.nq(), filter_, auth_, lvi::kStateChannel, lvi::kCommandChannel, 1e300);
  lvi::joint_command_t c{};
  c.session_id = 9;
  c.num_joints = 7;
  c.tau.assign(7, 1.0);
  std::vector<uint8_t> buf;
  const int len = auth_.EncodeSigned(lvi::kCommandChannel, c, buf);
  ASSERT_GT(len, 0);
  lcm_.publish(lvi::kCommandChannel, buf.data(), static_cast<unsigned>(len));
  lcm_.handleTimeout(100);
  EXPECT_EQ(adapter.counters().malformed, 0);
  EXPECT_EQ(filter_.counters().by_reason[static_cast<int>(RejectReason::kJointCount)], 1);
}

}  // namespace
}  // namespace lvi::plant
