#pragma once
// Message authentication for every lvictl LCM message (docs/SECURITY.md).
//
// Every message type ends with `int8_t mac[32]`. The MAC is keyed BLAKE2b with a 32-byte output
// (libsodium's crypto_generichash, a PRF and MAC by design: RFC 7693, section 2.1) over
//
//     channel name || 0x00 || encoding[0 .. len - 32)
//
// i.e. the fingerprint and every field before the MAC (session, seq, times, payload), bound to
// the channel so that a message cannot be moved to another channel. A receiver calls Verify()
// on the raw bytes BEFORE anything reads a field (before lcm-gen's decode and before the layout
// check): a message that fails is dropped and counted by reason. Comparison is constant time
// (crypto_verify_32).
//
// --insecure: an Authenticator without a key signs nothing (the MAC stays all zero) and
// accepts every message; each binary then prints a warning on stderr (InsecureWarning()).
//
// Keys: 32 random bytes in a file that only its owner may read (no group/other permission bits),
// made by `lvi_keygen FILE` or `(umask 077; head -c 32 /dev/urandom > FILE)`.
//
// Heap-free after construction: Sign, Verify and EncodeSigned (once its buffer has the size).

#include <array>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "lvi/wire_check.h"

namespace lvi::wire {

inline constexpr int kKeyBytes = 32;
inline constexpr int kMacBytes = kMacFieldBytes;

// Why Verify() dropped a message.
enum class AuthCheck : int {
  kOk = 0,
  kTooShort,  // fewer bytes than a fingerprint and a MAC: not one of our messages
  kUnsigned,  // MAC all zero: the sender runs --insecure (or has no key)
  kBadMac,    // wrong key, corrupted, truncated, spliced or forged
  kTooLong,   // more than kMaxSignedBytes (lvi/wire_check.h): refused unhashed, O(1)
  kCount      // not a reason
};
const char* ToString(AuthCheck check);  // "ok", "too_short", "unsigned", "bad_mac", "too_long"

// Drops counted per reason. `ok` counts verified messages (all of them when insecure).
struct AuthCounters {
  int64_t ok = 0;
  int64_t too_short = 0;
  int64_t unsigned_mac = 0;
  int64_t bad_mac = 0;
  int64_t too_long = 0;
  int64_t dropped() const { return too_short + unsigned_mac + bad_mac + too_long; }
  void Count(AuthCheck c);
};

// A bad, missing, unsafe or unreadable key file. what() is one line naming the file.
class KeyError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

using Key = std::array<uint8_t, kKeyBytes>;

// Reads a key file, treated as a secret: opened with O_NOFOLLOW | O_NONBLOCK (a symbolic link is
// refused; a FIFO or device never blocks), then fstat'ed: a regular file owned by the calling
// (effective) user, exactly 32 bytes, not all zero, with no group or other permission bits (mode
// 0600 or 0400), in a directory owned by the caller or root that group and others cannot write
// unless it is sticky (/tmp-style). Throws KeyError (one line naming the file) otherwise; never
// blocks.
Key LoadKeyFile(const std::string& path);

// Creates `path` (which must not exist) with mode 0600 and 32 bytes from libsodium's CSPRNG.
// Throws KeyError.
void WriteNewKeyFile(const std::string& path);

// Makes the process non-dumpable (prctl(PR_SET_DUMPABLE, 0): no core file, no ptrace attach by
// the same user), as every process holding a key should. FromOptions calls it. Throws KeyError.
void ProtectKeyProcess();

class Authenticator {
 public:
  // Insecure: signs nothing, accepts everything.
  Authenticator();
  // Holds one copy of the key in libsodium's guarded memory (sodium_malloc: guard pages, excluded
  // from core dumps, zeroed when freed), mlock'ed (a warning on stderr if the lock limit refuses);
  // copies share it. Throws KeyError if that memory cannot be allocated.
  explicit Authenticator(const Key& key);
  ~Authenticator();
  Authenticator(const Authenticator&) = default;
  Authenticator& operator=(const Authenticator&) = default;

  // From the command-line pair every binary has: exactly one of a key file and --insecure.
  // With a key file: ProtectKeyProcess(), and the key held as in Authenticator(const Key&).
  // Throws KeyError (both or neither given, or a bad key file).
  static Authenticator FromOptions(const std::string& key_file, bool insecure);

  bool secure() const { return secure_; }

  // Writes the MAC of buf[0, len - 32) into buf[len - 32, len); zeros when insecure.
  // Returns false (and writes nothing) when len < 8 + 32.
  bool Sign(const std::string& channel, uint8_t* buf, int len) const;

  // Checks the MAC of a received message. A buffer longer than kMaxSignedBytes is kTooLong
  // before anything is hashed, with or without a key (a rejection costs O(1) whatever its
  // claimed length). Insecure: kOk for every other buffer.
  AuthCheck Verify(const std::string& channel, const void* buf, int len) const;

  // Encodes an lcm-gen message into buf (resized only when too small) and signs it. Returns
  // the encoded length, or -1 if encoding failed.
  template <class Msg>
  int EncodeSigned(const std::string& channel, const Msg& msg, std::vector<uint8_t>& buf) const {
    const int len = msg.getEncodedSize();
    if (len < 8 + kMacBytes) return -1;
    if (buf.size() < static_cast<size_t>(len)) buf.resize(static_cast<size_t>(len));
    if (msg.encode(buf.data(), 0, len) != len) return -1;
    return Sign(channel, buf.data(), len) ? len : -1;
  }

 private:
  void Mac(const std::string& channel, const uint8_t* data, int len, uint8_t out[kMacBytes]) const;
  std::shared_ptr<const uint8_t> key_;  // kKeyBytes in sodium_malloc'ed memory; null = insecure
  bool secure_ = false;
};

// The one warning every binary prints on stderr when it runs with --insecure.
std::string InsecureWarning(const std::string& program);

}  // namespace lvi::wire
