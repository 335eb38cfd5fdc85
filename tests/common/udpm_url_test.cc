// common/transport/udpm_bus.h: every option of LCM's udpm URL is honoured or refused with one
// line; nothing is silently ignored (lvi_controller used to drop recv_buf_size).
#include "common/transport/udpm_bus.h"

#include <string>

#include <gtest/gtest.h>

namespace lvi::transport {
namespace {

TEST(UdpmUrl, ParsesGroupPortAndTheOptionsItHonours) {
  UdpmUrl u;
  EXPECT_EQ(ParseUdpmUrl("udpm://239.1.2.3:7000?ttl=1&recv_buf_size=1048576", u), "");
  EXPECT_EQ(u.group, "239.1.2.3");
  EXPECT_EQ(u.port, 7000);
  EXPECT_EQ(u.ttl, 1);
  EXPECT_EQ(u.recv_buf_size, 1048576);
  UdpmUrl d;
  EXPECT_EQ(ParseUdpmUrl("udpm://", d), "");
  EXPECT_EQ(d.group, "239.255.76.67");
  EXPECT_EQ(d.port, 7667);
  EXPECT_EQ(d.ttl, 0);
  EXPECT_EQ(d.recv_buf_size, 0);
}

TEST(UdpmUrl, RefusesUnknownOptionsAndBadValuesWithOneLine) {
  for (const std::string url :
       {"udpm://239.255.76.67:7667?ttl=0&transmit_only=true", "udpm://239.255.76.67:7667?ttl=256",
        "udpm://239.255.76.67:7667?ttl=-1", "udpm://239.255.76.67:7667?ttl=x",
        "udpm://239.255.76.67:7667?recv_buf_size=0", "udpm://239.255.76.67:7667?recv_buf_size=1k",
        "udpm://239.255.76.67:0", "udpm://239.255.76.67:70000", "memq://", "file:///tmp/x",
        "udpm://239.255.76.67:7667?split=2", "udpm://239.255.76.67:7667?split=yes",
        "udpm://239.255.76.67:65535?split=1"}) {
    UdpmUrl u;
    const std::string why = ParseUdpmUrl(url, u);
    EXPECT_FALSE(why.empty()) << url;
    EXPECT_EQ(why.find('\n'), std::string::npos) << why;
  }
}

TEST(UdpmUrl, SplitIsOffUnlessTheUrlSaysSplitOne) {
  UdpmUrl u;
  EXPECT_EQ(ParseUdpmUrl("udpm://239.255.76.67:7667?ttl=0&split=1", u), "");
  EXPECT_TRUE(u.split);
  EXPECT_EQ(ParseUdpmUrl("udpm://239.255.76.67:7667?split=0", u), "");
  EXPECT_FALSE(u.split);
  EXPECT_TRUE(IsSplitUrl("udpm://239.255.76.67:7667?split=1&ttl=0"));
  EXPECT_FALSE(IsSplitUrl("udpm://239.255.76.67:7667?ttl=0"));
  EXPECT_FALSE(IsSplitUrl("udpm://239.255.76.67:7667?split=7"));  // refused, so not split
  EXPECT_FALSE(IsSplitUrl("memq://"));
}

TEST(UdpmUrl, TheBusRefusesWhatTheParserRefuses) {
  EXPECT_THROW(UdpmBus("udpm://239.255.76.67:7667?ttl=0&foo=1", {"LVI_STATE"}), std::runtime_error);
  EXPECT_THROW(UdpmBus("udpm://10.0.0.1:7667?ttl=0", {"LVI_STATE"}), std::runtime_error);  // not multicast
  EXPECT_FALSE(IsUdpmUrl("memq://"));
  EXPECT_TRUE(IsUdpmUrl("udpm://239.255.76.67:7667?ttl=0"));
}

}  // namespace
// The spin window's math (SpinWaitUntilNs), oracle: the header's rule. Times in ns from 0: the
// window [100, 150), the deadline 300.
TEST(UdpmSpinWindow, SleepsBeforeTheWindowSpinsInsideItAndSleepsToTheDeadlineAfter) {
  EXPECT_EQ(SpinWaitUntilNs(0, 300, 100, 150), 100);     // not open yet: sleep until it opens
  EXPECT_EQ(SpinWaitUntilNs(99, 300, 100, 150), 100);
  EXPECT_EQ(SpinWaitUntilNs(0, 50, 100, 150), 50);       // ... or the earlier deadline
  EXPECT_EQ(SpinWaitUntilNs(100, 300, 100, 150), 100);   // inside: now (spin)
  EXPECT_EQ(SpinWaitUntilNs(149, 300, 100, 150), 149);
  EXPECT_EQ(SpinWaitUntilNs(150, 300, 100, 150), 300);   // closed: sleep to the deadline
  EXPECT_EQ(SpinWaitUntilNs(200, 300, 100, 150), 300);
}

TEST(UdpmSpinWindow, AnEmptyWindowNeverSpins) {
  for (int64_t now : {0, 100, 120, 200}) {
    EXPECT_EQ(SpinWaitUntilNs(now, 300, 0, 0), 300) << now;      // the default: no window
    EXPECT_EQ(SpinWaitUntilNs(now, 300, 120, 120), 300) << now;  // from == until
    EXPECT_EQ(SpinWaitUntilNs(now, 300, 150, 100), 300) << now;  // from > until
  }
}

}  // namespace lvi::transport
