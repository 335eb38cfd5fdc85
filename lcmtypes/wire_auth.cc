#include "lvi/wire_auth.h"

#include <fcntl.h>
#include <sys/prctl.h>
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

namespace {

// Throws unless the directory holding `path` is safe for a secret: owned by the caller or root,
// and not writable by group or others unless sticky (/tmp-style: others may not rename or delete
// a file they do not own there, and the file itself is checked to be the caller's).
void CheckKeyDirectory(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) throw KeyError("key file '" + path + "': directory '" + dir + "': " + Errno());
  if (st.st_uid != ::geteuid() && st.st_uid != 0) {
    throw KeyError("key file '" + path + "': directory '" + dir + "' belongs to another user (uid " +
                   std::to_string(st.st_uid) + "), who could replace the key");
  }
  if ((st.st_mode & (S_IWGRP | S_IWOTH)) != 0 && (st.st_mode & S_ISVTX) == 0) {
    throw KeyError("key file '" + path + "': directory '" + dir + "' has mode " + Octal(st.st_mode) +
                   ": writable by group or others (without the sticky bit), who could replace the key");
  }
}

}  // namespace

Key LoadKeyFile(const std::string& path) {
  InitSodium();
  if (path.empty()) throw KeyError("key file: empty path");
  // O_NOFOLLOW: a symbolic link is refused (ELOOP). O_NONBLOCK: a FIFO or a device does not block
  // the open (it is then refused as not a regular file); it has no effect on a regular file.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOCTTY | O_NOFOLLOW | O_NONBLOCK);
  if (fd < 0) {
    if (errno == ELOOP) throw KeyError("key file '" + path + "' is a symbolic link: give the file itself");
    throw KeyError("key file '" + path + "': " + Errno());
  }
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
  if (st.st_uid != ::geteuid()) {
    ::close(fd);
    throw KeyError("key file '" + path + "' belongs to uid " + std::to_string(st.st_uid) +
                   ", not to this process's user (uid " + std::to_string(::geteuid()) + ")");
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
  try {
    CheckKeyDirectory(path);
  } catch (...) {
    ::close(fd);
    throw;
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

Authenticator::Authenticator(const Key& key) : secure_(true) {
  InitSodium();
  // One copy of the key, in memory that libsodium allocates between guard pages, excludes from
  // core dumps (MADV_DONTDUMP) and zeroes when freed; copies of the Authenticator share it.
  auto* p = static_cast<uint8_t*>(sodium_malloc(kKeyBytes));
  if (p == nullptr) throw KeyError("cannot allocate protected memory for the key");
  std::memcpy(p, key.data(), kKeyBytes);
  key_.reset(p, [](uint8_t* q) { sodium_free(q); });
  if (sodium_mlock(p, kKeyBytes) != 0) {
    std::fprintf(stderr, "warning: cannot lock the key in memory (mlock: %s); it may be swapped out\n",
                 Errno().c_str());
  }
}

Authenticator::~Authenticator() = default;

void ProtectKeyProcess() {
  // No core dump (it would hold the key) and no ptrace attach by other processes of the user.
  if (::prctl(PR_SET_DUMPABLE, 0, 0, 0, 0) != 0) {
    throw KeyError(std::string("prctl(PR_SET_DUMPABLE, 0) failed: ") + Errno());
  }
}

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
  Key key = LoadKeyFile(key_file);
  ProtectKeyProcess();
  Authenticator a(key);
  sodium_memzero(key.data(), key.size());
  return a;
}

void Authenticator::Mac(const std::string& channel, const uint8_t* data, int len,
                        uint8_t out[kMacBytes]) const {
  crypto_generichash_state st;
  crypto_generichash_init(&st, key_.get(), kKeyBytes, kMacBytes);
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
