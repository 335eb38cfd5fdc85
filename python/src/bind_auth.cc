// lvictl.sign / lvictl.verify: the message authentication of lcmtypes/include/lvi/wire_auth.h.
// The Authenticator of a key (its copy in libsodium's guarded, locked memory: a few system calls
// to make) is made once and kept for the next calls with the same key.
#include <array>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <sodium.h>

#include <nanobind/stl/string.h>

#include "bindings.h"
#include "convert.h"
#include "lvi/wire_auth.h"

namespace lvi::python {

namespace {

// A key: 32 bytes, or a key file path (str / os.PathLike) read with wire::LoadKeyFile.
wire::Key ToKey(nb::handle key) {
  if (nb::isinstance<nb::bytes>(key)) {
    const nb::bytes b = nb::borrow<nb::bytes>(key);
    if (b.size() != static_cast<size_t>(wire::kKeyBytes))
      throw std::invalid_argument("key: expected " + std::to_string(wire::kKeyBytes) + " bytes, got " +
                                  std::to_string(b.size()));
    wire::Key k;
    std::memcpy(k.data(), b.c_str(), k.size());
    return k;
  }
  const std::string path = nb::cast<std::string>(nb::module_::import_("os").attr("fspath")(key));
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw FileMissing("key file " + path + ": cannot open");
  try {
    return wire::LoadKeyFile(path);
  } catch (const wire::KeyError& e) {
    throw std::invalid_argument(e.what());
  }
}

// The Authenticators of the last kMaxKeys keys used, found by a digest of the key (BLAKE2b:
// the key itself is kept only in the Authenticator's guarded memory). Touched with the GIL held.
class AuthCache {
 public:
  const wire::Authenticator& Get(const wire::Key& key) {
    Digest digest{};
    crypto_generichash(digest.data(), digest.size(), key.data(), key.size(), nullptr, 0);
    for (const Entry& e : entries_)
      if (sodium_memcmp(e.digest.data(), digest.data(), digest.size()) == 0) return *e.auth;
    auto auth = std::make_unique<wire::Authenticator>(key);
    if (entries_.size() >= kMaxKeys) entries_.erase(entries_.begin());
    entries_.push_back({digest, std::move(auth)});
    return *entries_.back().auth;
  }

 private:
  static constexpr size_t kMaxKeys = 8;
  using Digest = std::array<unsigned char, crypto_generichash_BYTES>;
  struct Entry {
    Digest digest;
    std::unique_ptr<wire::Authenticator> auth;
  };
  std::vector<Entry> entries_;
};

// The Authenticator of a key argument (ToKey's: bytes or a key file, read on every call).
const wire::Authenticator& AuthFor(nb::handle key) {
  static AuthCache* cache = new AuthCache();  // never destroyed (no teardown order issue at exit)
  return cache->Get(ToKey(key));
}

}  // namespace

void BindAuth(nb::module_& m) {
  m.def("sign", [](const std::string& channel, nb::bytes message, nb::handle key) {
          const wire::Authenticator& auth = AuthFor(key);
          std::string buf(message.c_str(), message.size());
          if (!auth.Sign(channel, reinterpret_cast<uint8_t*>(buf.data()), static_cast<int>(buf.size())))
            throw std::invalid_argument("message: expected at least " + std::to_string(8 + wire::kMacBytes) +
                                        " bytes (a fingerprint and the mac field), got " +
                                        std::to_string(buf.size()));
          return nb::bytes(buf.data(), buf.size());
        },
        nb::arg("channel"), nb::arg("payload"), nb::arg("key"),
        "Signs an encoded lvictl message for `channel`: returns `payload` (bytes of msg.encode(), "
        "ending with the 32-byte mac field) with the MAC, keyed BLAKE2b over channel || 0x00 || "
        "payload[:-32], written into its last 32 bytes. key: 32 bytes or a key file path (mode "
        "0600/0400, as lvi_keygen makes).");
  m.def("auth_check", [](const std::string& channel, nb::bytes message, nb::handle key) {
          const wire::Authenticator& auth = AuthFor(key);
          return std::string(wire::ToString(
              auth.Verify(channel, message.c_str(), static_cast<int>(message.size()))));
        },
        nb::arg("channel"), nb::arg("message"), nb::arg("key"),
        "Checks a received message's MAC as every lvictl receiver does and says why it fails: "
        "\"ok\", \"too_short\", \"unsigned\" (mac all zero) or \"bad_mac\" (constant-time comparison).");
  m.def("verify", [](const std::string& channel, nb::bytes message, nb::handle key) {
          const wire::Authenticator& auth = AuthFor(key);
          return auth.Verify(channel, message.c_str(), static_cast<int>(message.size())) ==
                 wire::AuthCheck::kOk;
        },
        nb::arg("channel"), nb::arg("message"), nb::arg("key"),
        "True when `message` (received on `channel`) carries a valid MAC under `key`; "
        "auth_check() says why not.");
}

}  // namespace lvi::python
