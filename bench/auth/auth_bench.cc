// Cost of authenticating one lvictl message (docs/SECURITY.md, "Cost"). A small harness that
// prints one JSON object: for each MAC candidate and each message type (the real encoded sizes
// for 6 joints), the time per message of signing and of verifying, median and p99 over batches.
//
//   build/bench/auth/auth_bench [--batches 2000] [--batch 50]
// (small batches, so that the p99 is that of a message, not of a preempted batch; "mallocs" is
// the number of heap allocations per message)
//
// Candidates, all over the same bytes (channel name, a zero byte, the encoding before the MAC):
//   lvi_blake2b      lvi::wire::Authenticator (libsodium keyed BLAKE2b-256), what runs
//   sodium_hmac256   libsodium crypto_auth_hmacsha256 (one-shot, key each time)
//   sodium_hmac512   libsodium crypto_auth (HMAC-SHA-512-256)
//   openssl_hmac256  OpenSSL 3 EVP_MAC "HMAC"/SHA256, context keyed once, EVP_MAC_init per
//                    message (the cheapest EVP way to reuse a key)
//   openssl_blake2b  OpenSSL 3 EVP_MAC "BLAKE2BMAC", 32-byte output, keyed once
// Verification of a message that fails (a keyless sender's zero MAC; a wrong MAC) is measured
// for lvi_blake2b: that is what a flood costs per message.
#include <openssl/core_names.h>
#include <openssl/evp.h>
#include <sodium.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "lvi/channels.h"
#include "lvi/control_status_t.hpp"
#include "lvi/joint_command_t.hpp"
#include "lvi/joint_state_t.hpp"
#include "lvi/wire_auth.h"

// Heap allocations per message are part of the cost (the per-tick path must not allocate):
// malloc/calloc/realloc are counted here, forwarding to glibc.
extern "C" void* __libc_malloc(size_t);
extern "C" void* __libc_calloc(size_t, size_t);
extern "C" void* __libc_realloc(void*, size_t);
static volatile long g_allocs = 0;
extern "C" void* malloc(size_t n) { ++g_allocs; return __libc_malloc(n); }
extern "C" void* calloc(size_t a, size_t b) { ++g_allocs; return __libc_calloc(a, b); }
extern "C" void* realloc(void* p, size_t n) { ++g_allocs; return __libc_realloc(p, n); }

namespace {

using Clock = std::chrono::steady_clock;

struct Stats {
  double median_ns = 0, p99_ns = 0, min_ns = 0;
  double allocs_per_op = 0;
};

Stats Measure(const std::function<void()>& op, int batches, int batch) {
  std::vector<double> per_op;
  per_op.reserve(static_cast<size_t>(batches));
  for (int i = 0; i < 200; ++i) op();  // warm up
  const long a0 = g_allocs;
  for (int i = 0; i < 1000; ++i) op();
  const double allocs = static_cast<double>(g_allocs - a0) / 1000.0;
  for (int b = 0; b < batches; ++b) {
    const auto t0 = Clock::now();
    for (int i = 0; i < batch; ++i) op();
    const auto t1 = Clock::now();
    per_op.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / batch);
  }
  std::sort(per_op.begin(), per_op.end());
  Stats s;
  s.median_ns = per_op[per_op.size() / 2];
  s.p99_ns = per_op[std::min(per_op.size() - 1, per_op.size() * 99 / 100)];
  s.min_ns = per_op.front();
  s.allocs_per_op = allocs;
  return s;
}

struct Msg {
  std::string type, channel;
  std::vector<uint8_t> bytes;
};

class OsslMac {
 public:
  OsslMac(const char* alg, const char* digest, const uint8_t* key, size_t keylen) {
    mac_ = EVP_MAC_fetch(nullptr, alg, nullptr);
    if (mac_ == nullptr) return;
    ctx_ = EVP_MAC_CTX_new(mac_);
    OSSL_PARAM params[3];
    int k = 0;
    size_t outlen = 32;
    if (digest != nullptr) {
      params[k++] = OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, const_cast<char*>(digest), 0);
    } else {
      params[k++] = OSSL_PARAM_construct_size_t(OSSL_MAC_PARAM_SIZE, &outlen);
    }
    params[k] = OSSL_PARAM_construct_end();
    ok_ = EVP_MAC_init(ctx_, key, keylen, params) == 1;
  }
  ~OsslMac() {
    EVP_MAC_CTX_free(ctx_);
    EVP_MAC_free(mac_);
  }
  bool ok() const { return ok_; }
  void Mac(const std::string& ch, const uint8_t* d, size_t n, uint8_t* out) {
    // Re-initialise with the stored key (NULL key keeps it), then one message.
    EVP_MAC_init(ctx_, nullptr, 0, nullptr);
    const uint8_t zero = 0;
    EVP_MAC_update(ctx_, reinterpret_cast<const uint8_t*>(ch.data()), ch.size());
    EVP_MAC_update(ctx_, &zero, 1);
    EVP_MAC_update(ctx_, d, n);
    size_t len = 0;
    EVP_MAC_final(ctx_, out, &len, 64);
  }

 private:
  EVP_MAC* mac_ = nullptr;
  EVP_MAC_CTX* ctx_ = nullptr;
  bool ok_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  int batches = 2000, batch = 50;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--batches" && i + 1 < argc) batches = std::atoi(argv[++i]);
    else if (a == "--batch" && i + 1 < argc) batch = std::atoi(argv[++i]);
    else if (a == "-h" || a == "--help") {
      std::printf("usage: auth_bench [--batches N] [--batch M]\n  prints JSON: ns per message, "
                  "median and p99 over N batches of M messages\n");
      return 0;
    } else {
      std::fprintf(stderr, "auth_bench: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  if (batches < 10 || batch < 1) {
    std::fprintf(stderr, "auth_bench: --batches >= 10 and --batch >= 1\n");
    return 2;
  }
  if (sodium_init() < 0) return 1;
  lvi::wire::Key key{};
  randombytes_buf(key.data(), key.size());
  const lvi::wire::Authenticator auth(key);

  std::vector<Msg> msgs;
  {
    lvi::joint_state_t s{};
    s.num_joints = 6;
    s.q.assign(6, 0.1); s.qd.assign(6, 0.2); s.tau.assign(6, 0.3);
    Msg m{"joint_state_t", lvi::kStateChannel, {}};
    auth.EncodeSigned(m.channel, s, m.bytes);
    m.bytes.resize(static_cast<size_t>(s.getEncodedSize()));
    msgs.push_back(m);
    lvi::joint_command_t c{};
    c.num_joints = 6;
    c.tau.assign(6, 1.0);
    Msg mc{"joint_command_t", lvi::kCommandChannel, {}};
    auth.EncodeSigned(mc.channel, c, mc.bytes);
    mc.bytes.resize(static_cast<size_t>(c.getEncodedSize()));
    msgs.push_back(mc);
    lvi::control_status_t st{};
    st.scheme = "mtn";
    st.solver_status = "solved";
    st.num_joints = 6;
    st.x.assign(6, 0.0); st.qdd.assign(6, 0.0);
    Msg ms{"control_status_t", lvi::kStatusChannel, {}};
    auth.EncodeSigned(ms.channel, st, ms.bytes);
    ms.bytes.resize(static_cast<size_t>(st.getEncodedSize()));
    msgs.push_back(ms);
  }

  OsslMac ossl_hmac("HMAC", "SHA256", key.data(), key.size());
  OsslMac ossl_b2("BLAKE2BMAC", nullptr, key.data(), key.size());
  std::string out = "{\"unit\": \"ns per message\", \"batches\": " + std::to_string(batches) +
                    ", \"batch\": " + std::to_string(batch) + ", \"messages\": [";
  volatile uint8_t sink = 0;
  for (size_t mi = 0; mi < msgs.size(); ++mi) {
    Msg& m = msgs[mi];
    const int len = static_cast<int>(m.bytes.size());
    const size_t body = m.bytes.size() - lvi::wire::kMacBytes;
    std::vector<uint8_t> work = m.bytes;
    std::vector<uint8_t> concat(m.channel.size() + 1 + body);
    uint8_t tag[64];
    auto row = [&](const char* name, const Stats& s) {
      char buf[240];
      std::snprintf(buf, sizeof buf,
                    "\"%s\": {\"median\": %.1f, \"p99\": %.1f, \"min\": %.1f, \"mallocs\": %.2f}",
                    name, s.median_ns, s.p99_ns, s.min_ns, s.allocs_per_op);
      return std::string(buf);
    };
    std::vector<std::string> rows;
    rows.push_back(row("lvi_blake2b_sign", Measure([&] { auth.Sign(m.channel, work.data(), len); sink ^= work[0]; }, batches, batch)));
    auth.Sign(m.channel, work.data(), len);
    rows.push_back(row("lvi_blake2b_verify_ok", Measure([&] {
      sink ^= static_cast<uint8_t>(auth.Verify(m.channel, work.data(), len)); }, batches, batch)));
    std::vector<uint8_t> unsigned_msg = work;
    std::memset(unsigned_msg.data() + body, 0, lvi::wire::kMacBytes);
    rows.push_back(row("lvi_blake2b_verify_unsigned", Measure([&] {
      sink ^= static_cast<uint8_t>(auth.Verify(m.channel, unsigned_msg.data(), len)); }, batches, batch)));
    std::vector<uint8_t> bad = work;
    bad[body] ^= 1;
    rows.push_back(row("lvi_blake2b_verify_bad_mac", Measure([&] {
      sink ^= static_cast<uint8_t>(auth.Verify(m.channel, bad.data(), len)); }, batches, batch)));
    // The one-shot libsodium HMACs take one buffer: channel, zero, body copied together.
    auto fill = [&] {
      std::memcpy(concat.data(), m.channel.data(), m.channel.size());
      concat[m.channel.size()] = 0;
      std::memcpy(concat.data() + m.channel.size() + 1, work.data(), body);
    };
    rows.push_back(row("sodium_hmac256", Measure([&] {
      fill();
      crypto_auth_hmacsha256(tag, concat.data(), concat.size(), key.data());
      sink ^= tag[0]; }, batches, batch)));
    rows.push_back(row("sodium_hmac512_256", Measure([&] {
      fill();
      crypto_auth(tag, concat.data(), concat.size(), key.data());
      sink ^= tag[0]; }, batches, batch)));
    if (ossl_hmac.ok()) {
      rows.push_back(row("openssl_hmac256", Measure([&] {
        ossl_hmac.Mac(m.channel, work.data(), body, tag); sink ^= tag[0]; }, batches, batch)));
    }
    if (ossl_b2.ok()) {
      rows.push_back(row("openssl_blake2b", Measure([&] {
        ossl_b2.Mac(m.channel, work.data(), body, tag); sink ^= tag[0]; }, batches, batch)));
    }
    out += std::string(mi ? ", " : "") + "{\"type\": \"" + m.type + "\", \"bytes\": " +
           std::to_string(len) + ", ";
    for (size_t r = 0; r < rows.size(); ++r) out += (r ? ", " : "") + rows[r];
    out += "}";
  }
  out += "]}";
  std::printf("%s\n", out.c_str());
  return sink == 255 ? 3 : 0;  // keeps the work observable
}
