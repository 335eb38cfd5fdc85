// lvi/wire_auth.h: the MAC of every message and the key files.
#include "lvi/wire_auth.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/channels.h"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_check.h"

namespace lvi::wire {
namespace {

namespace fs = std::filesystem;

Key CountingKey() {
  Key k{};
  for (size_t i = 0; i < k.size(); ++i) k[i] = static_cast<uint8_t>(i);
  return k;
}

joint_command_t Command() {
  joint_command_t c{};
  c.utime = 123456;
  c.seq = 42;
  c.state_seq = 41;
  c.session_id = 0x1234567890;
  c.plant_session_id = 77;
  c.publish_wall_utime = 1700000000000000;
  c.num_joints = 6;
  c.tau = {1.0, -2.0, 3.5, 0.0, 0.25, -7.0};
  return c;
}

// Known answer from an independent implementation of keyed BLAKE2b (RFC 7693): CPython's
// hashlib, python3 -c "import hashlib; key = bytes(range(32)); body = bytes((i * 7 + 3) % 256
// for i in range(100)); print(hashlib.blake2b(b'PUMA560_COMMAND' + b'\x00' + body, key=key,
// digest_size=32).hexdigest())".
TEST(WireAuth, MacMatchesAnIndependentBlake2bImplementation) {
  std::vector<uint8_t> msg(100 + kMacBytes);
  for (int i = 0; i < 100; ++i) msg[static_cast<size_t>(i)] = static_cast<uint8_t>((i * 7 + 3) % 256);
  const Authenticator auth(CountingKey());
  // The channel string is part of the known answer: the literal, not lvi::kCommandChannel.
  ASSERT_TRUE(auth.Sign("PUMA560_COMMAND", msg.data(), static_cast<int>(msg.size())));
  char hex[2 * kMacBytes + 1];
  for (int i = 0; i < kMacBytes; ++i) std::snprintf(hex + 2 * i, 3, "%02x", msg[100 + static_cast<size_t>(i)]);
  EXPECT_STREQ(hex, "9458579717329024e47b6cb26c80415e1cae073faf5562fef8f2d543f7ca33d3");
  EXPECT_EQ(auth.Verify("PUMA560_COMMAND", msg.data(), static_cast<int>(msg.size())), AuthCheck::kOk);
}

// Every single-bit change anywhere in a signed command (fingerprint, session, seq, times,
// joint count, torques, the MAC itself) fails verification.
TEST(WireAuth, EveryBitFlipIsDetected) {
  const Authenticator auth(CountingKey());
  std::vector<uint8_t> buf;
  const int len = auth.EncodeSigned(kCommandChannel, Command(), buf);
  ASSERT_EQ(len, kJointCommandFixedBytes + 6 * kJointCommandBytesPerJoint);
  ASSERT_EQ(auth.Verify(kCommandChannel, buf.data(), len), AuthCheck::kOk);
  int detected = 0;
  for (int bit = 0; bit < 8 * len; ++bit) {
    std::vector<uint8_t> b(buf.begin(), buf.begin() + len);
    b[static_cast<size_t>(bit / 8)] ^= static_cast<uint8_t>(1u << (bit % 8));
    const AuthCheck r = auth.Verify(kCommandChannel, b.data(), len);
    if (r == AuthCheck::kBadMac) ++detected;
  }
  EXPECT_EQ(detected, 8 * len);
}

TEST(WireAuth, ChannelKeyLengthAndZeroMacAreBound) {
  const Authenticator auth(CountingKey());
  Key other_key = CountingKey();
  other_key[31] ^= 1;
  const Authenticator other(other_key);
  std::vector<uint8_t> buf;
  const int len = auth.EncodeSigned(kCommandChannel, Command(), buf);
  EXPECT_EQ(auth.Verify(kStateChannel, buf.data(), len), AuthCheck::kBadMac);   // moved
  EXPECT_EQ(other.Verify(kCommandChannel, buf.data(), len), AuthCheck::kBadMac);  // other key
  EXPECT_EQ(auth.Verify(kCommandChannel, buf.data(), len - 1), AuthCheck::kBadMac);  // truncated
  EXPECT_EQ(auth.Verify(kCommandChannel, buf.data(), 39), AuthCheck::kTooShort);
  EXPECT_EQ(auth.Verify(kCommandChannel, nullptr, 0), AuthCheck::kTooShort);
  // A keyless sender: the MAC stays zero and is reported as unsigned.
  const Authenticator insecure;
  std::vector<uint8_t> plain;
  const int plen = insecure.EncodeSigned(kCommandChannel, Command(), plain);
  ASSERT_EQ(plen, len);
  for (int i = len - kMacBytes; i < len; ++i) EXPECT_EQ(plain[static_cast<size_t>(i)], 0);
  EXPECT_EQ(auth.Verify(kCommandChannel, plain.data(), plen), AuthCheck::kUnsigned);
  // ... and an insecure receiver accepts anything (that is what --insecure means).
  EXPECT_EQ(insecure.Verify(kCommandChannel, buf.data(), 3), AuthCheck::kOk);
  EXPECT_FALSE(insecure.secure());
}

TEST(WireAuth, EncodeSignedReusesItsBuffer) {
  const Authenticator auth(CountingKey());
  std::vector<uint8_t> buf;
  const joint_command_t c = Command();
  ASSERT_GT(auth.EncodeSigned(kCommandChannel, c, buf), 0);
  const uint8_t* data = buf.data();
  const size_t cap = buf.capacity();
  for (int i = 0; i < 10; ++i) ASSERT_GT(auth.EncodeSigned(kCommandChannel, c, buf), 0);
  EXPECT_EQ(buf.data(), data);
  EXPECT_EQ(buf.capacity(), cap);
}

TEST(WireAuth, MessagesDecodeWithTheMacAsTheirLastField) {
  // The MAC is an ordinary field: lcm-gen's decoders (and lcm-spy) read the message as usual.
  const Authenticator auth(CountingKey());
  std::vector<uint8_t> buf;
  const int len = auth.EncodeSigned(kCommandChannel, Command(), buf);
  joint_command_t d{};
  ASSERT_EQ(d.decode(buf.data(), 0, len), len);
  EXPECT_EQ(d.seq, 42);
  EXPECT_EQ(d.plant_session_id, 77);
  EXPECT_EQ(0, std::memcmp(d.mac, buf.data() + len - kMacBytes, kMacBytes));
  EXPECT_TRUE(JointCommandLayoutOk(buf.data(), len));
}

class KeyFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("lvi_key_test_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const char* f) const { return (dir_ / f).string(); }
  fs::path dir_;
};

TEST_F(KeyFileTest, NewKeysAreRandomPrivateAndLoad) {
  WriteNewKeyFile(Path("a.key"));
  WriteNewKeyFile(Path("b.key"));
  struct stat st {};
  ASSERT_EQ(::stat(Path("a.key").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  EXPECT_EQ(st.st_size, kKeyBytes);
  const Key a = LoadKeyFile(Path("a.key"));
  const Key b = LoadKeyFile(Path("b.key"));
  EXPECT_NE(a, b);  // 2^-256 chance of a false failure
  EXPECT_THROW(WriteNewKeyFile(Path("a.key")), KeyError);  // never overwrites
  EXPECT_EQ(LoadKeyFile(Path("a.key")), a);
}

TEST_F(KeyFileTest, UnsafeOrMalformedKeyFilesAreRefused) {
  WriteNewKeyFile(Path("k"));
  for (mode_t m : {0644, 0640, 0604, 0660, 0606}) {
    ASSERT_EQ(::chmod(Path("k").c_str(), m), 0);
    EXPECT_THROW(LoadKeyFile(Path("k")), KeyError) << std::oct << m;
  }
  ASSERT_EQ(::chmod(Path("k").c_str(), 0400), 0);
  EXPECT_NO_THROW(LoadKeyFile(Path("k")));
  for (int size : {0, 31, 33, 64}) {
    const std::string p = Path(("s" + std::to_string(size)).c_str());
    { std::ofstream f(p, std::ios::binary); f << std::string(static_cast<size_t>(size), 'x'); }
    ASSERT_EQ(::chmod(p.c_str(), 0600), 0);
    EXPECT_THROW(LoadKeyFile(p), KeyError) << size;
  }
  { std::ofstream f(Path("zero"), std::ios::binary); f << std::string(32, '\0'); }
  ASSERT_EQ(::chmod(Path("zero").c_str(), 0600), 0);
  EXPECT_THROW(LoadKeyFile(Path("zero")), KeyError);
  EXPECT_THROW(LoadKeyFile(Path("missing")), KeyError);
  EXPECT_THROW(LoadKeyFile(dir_.string()), KeyError);
  EXPECT_THROW(Authenticator::FromOptions("", false), KeyError);          // neither
  EXPECT_THROW(Authenticator::FromOptions(Path("k"), true), KeyError);    // both
  EXPECT_FALSE(Authenticator::FromOptions("", true).secure());
  EXPECT_TRUE(Authenticator::FromOptions(Path("k"), false).secure());
  try {
    ASSERT_EQ(::chmod(Path("k").c_str(), 0644), 0);
    LoadKeyFile(Path("k"));
    FAIL() << "no exception";
  } catch (const KeyError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos);  // one line
    EXPECT_NE(what.find(Path("k")), std::string::npos);
    EXPECT_NE(what.find("0644"), std::string::npos);
  }
}

}  // namespace
}  // namespace lvi::wire
