#include "lvi/wire_auth.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include <sodium.h>

namespace lvi::wire {

namespace {

void InitSodium() {
  // Thread-safe and idempotent; fails only when no entropy source can be opened.
  if (sodium_init() < 0) throw KeyError("libsodium could not be initialised (no entropy source)");
}

std::string Errno() { return std::strerror(errno); }

std::string Octal(unsigned mode) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04o", mode & 07777u);
  return buf;
}

}  // namespace

const char* ToString(AuthCheck check) {
  switch (check) {
    case AuthCheck::kOk: return "ok";
    case AuthCheck::kTooShort: return "too_short";
    case AuthCheck::kUnsigned: return "unsigned";
    case AuthCheck::kBadMac: return "bad_mac";
    case AuthCheck::kTooLong: return "too_long";
    case AuthCheck::kCount: break;
  }
  return "unknown";
}

void AuthCounters::Count(AuthCheck c) {
  switch (c) {
    case AuthCheck::kOk: ++ok; break;
    case AuthCheck::kTooShort: ++too_short; break;
    case AuthCheck::kUnsigned: ++unsigned_mac; break;
    case AuthCheck::kBadMac: ++bad_mac; break;
    case AuthCheck::kTooLong: ++too_long; break;
    case AuthCheck::kCount: break;
  }
}

Key LoadKeyFile(const std::string& path) {
  InitSodium();
  if (path.empty()) throw KeyError("key file: empty path");
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY);
  if (fd < 0) throw KeyError("key file '" + path + "': " + Errno());
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const std::string e = Errno();
    ::close(fd);
    throw KeyError("key file '" + path + "': " + e);
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw KeyError("key file '" + path + "' is not a regular file");
  }
  if ((st.st_mode & 077) != 0) {
    ::close(fd);
    throw KeyError("key file '" + path + "' has mode " + Octal(st.st_mode) +
                   ": group and others must have no access (chmod 600 '" + path + "')");
  }
  if (st.st_size != kKeyBytes) {
    ::close(fd);
    throw KeyError("key file '" + path + "' has " + std::to_string(st.st_size) +
                   " bytes, expected exactly " + std::to_string(kKeyBytes) +
                   " (make one with lvi_keygen)");
  }
  Key key{};
  size_t got = 0;
  while (got < key.size()) {
    const ssize_t r = ::read(fd, key.data() + got, key.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) {
      const std::string e = r < 0 ? Errno() : std::string("file shrank while reading");
      ::close(fd);
      sodium_memzero(key.data(), key.size());
      throw KeyError("key file '" + path + "': " + e);
    }
    got += static_cast<size_t>(r);
  }
  ::close(fd);
  if (sodium_is_zero(key.data(), key.size()) != 0) {
    throw KeyError("key file '" + path + "' is all zero bytes: not a random key");
  }
  return key;
}

void WriteNewKeyFile(const std::string& path) {
  InitSodium();
  if (path.empty()) throw KeyError("key file: empty path");
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600);
  if (fd < 0) throw KeyError("cannot create key file '" + path + "': " + Errno());
  // The umask cannot widen 0600, but an inherited ACL default could: set it explicitly.
  if (::fchmod(fd, 0600) != 0) {
    const std::string e = Errno();
    ::close(fd);
    ::unlink(path.c_str());
    throw KeyError("cannot set mode 0600 on '" + path + "': " + e);
  }
  Key key{};
  randombytes_buf(key.data(), key.size());
  size_t put = 0;
  while (put < key.size()) {
    const ssize_t w = ::write(fd, key.data() + put, key.size() - put);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const std::string e = Errno();
      ::close(fd);
      ::unlink(path.c_str());
      sodium_memzero(key.data(), key.size());
      throw KeyError("cannot write key file '" + path + "': " + e);
    }
    put += static_cast<size_t>(w);
  }
  sodium_memzero(key.data(), key.size());
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(path.c_str());
    throw KeyError("cannot write key file '" + path + "': " + Errno());
  }
}

Authenticator::Authenticator() { InitSodium(); }

Authenticator::Authenticator(const Key& key) : key_(key), secure_(true) { InitSodium(); }

Authenticator::~Authenticator() { sodium_memzero(key_.data(), key_.size()); }

Authenticator Authenticator::FromOptions(const std::string& key_file, bool insecure) {
  if (insecure && !key_file.empty()) {
    throw KeyError("--key-file and --insecure exclude each other");
  }
  if (insecure) return Authenticator();
  if (key_file.empty()) {
    throw KeyError(
        "no key: pass --key-file FILE (make one with lvi_keygen FILE; tools/launch.sh makes one "
        "per run) or --insecure");
  }
  return Authenticator(LoadKeyFile(key_file));
}

void Authenticator::Mac(const std::string& channel, const uint8_t* data, int len,
                        uint8_t out[kMacBytes]) const {
  crypto_generichash_state st;
  crypto_generichash_init(&st, key_.data(), key_.size(), kMacBytes);
  const uint8_t zero = 0;
  crypto_generichash_update(&st, reinterpret_cast<const uint8_t*>(channel.data()), channel.size());
  crypto_generichash_update(&st, &zero, 1);
  crypto_generichash_update(&st, data, static_cast<unsigned long long>(len));
  crypto_generichash_final(&st, out, kMacBytes);
}

bool Authenticator::Sign(const std::string& channel, uint8_t* buf, int len) const {
  if (buf == nullptr || len < 8 + kMacBytes) return false;
  uint8_t* mac = buf + (len - kMacBytes);
  if (!secure_) {
    std::memset(mac, 0, kMacBytes);
    return true;
  }
  Mac(channel, buf, len - kMacBytes, mac);
  return true;
}

AuthCheck Authenticator::Verify(const std::string& channel, const void* buf, int len) const {
  if (len > kMaxSignedBytes) return AuthCheck::kTooLong;  // before any hashing: O(1)
  if (!secure_) return AuthCheck::kOk;
  if (buf == nullptr || len < 8 + kMacBytes) return AuthCheck::kTooShort;
  const auto* bytes = static_cast<const uint8_t*>(buf);
  const uint8_t* got = bytes + (len - kMacBytes);
  if (sodium_is_zero(got, kMacBytes) != 0) return AuthCheck::kUnsigned;
  uint8_t want[kMacBytes];
  Mac(channel, bytes, len - kMacBytes, want);
  const bool ok = crypto_verify_32(want, got) == 0;
  sodium_memzero(want, sizeof want);
  return ok ? AuthCheck::kOk : AuthCheck::kBadMac;
}

std::string InsecureWarning(const std::string& program) {
  return program +
         ": WARNING: --insecure: messages are neither signed nor verified; anyone who can reach "
         "the LCM group can command the arm (docs/SECURITY.md)";
}

}  // namespace lvi::wire
