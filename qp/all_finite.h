#pragma once
// One finiteness test for the QP's input gate (qp/certificate.cc) and the Python bindings
// (python/src/bind_qp.cc): the input arrays are checked on every solve, so it is one branch-free
// integer pass the compiler vectorises.
#include <cstdint>
#include <cstring>

namespace lvi::qp {

// True when none of the `size` values at p is NaN or +-inf (no exponent field all ones).
inline bool AllFinite(const double* p, long size) {
  constexpr std::uint64_t kExponent = 0x7ff0000000000000ULL;
  std::uint64_t bad = 0;
  for (long i = 0; i < size; ++i) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, p + i, sizeof bits);
    bad |= static_cast<std::uint64_t>((bits & kExponent) == kExponent);
  }
  return bad == 0;
}

}  // namespace lvi::qp
