#pragma once
// One finiteness test for the QP's input gate (qp/certificate.cc) and the Python bindings
// (python/src/bind_qp.cc): the input arrays are checked on every solve, so it is one branch-free
// integer pass the compiler vectorises.
#include <cstdint>
#include <cstring>

namespace lvi::qp {

// True when none of the `size` values at p is NaN or +-inf (no exponent field all ones).
// Per value: the exponent field plus one unit of it carries into bit 63 exactly when the field
// is all ones; OR-ed over the array (and, add, or: a loop the compiler vectorises).
inline bool AllFinite(const double* p, long size) {
  constexpr std::uint64_t kExponent = 0x7ff0000000000000ULL;
  constexpr std::uint64_t kExponentUnit = 0x0010000000000000ULL;
  std::uint64_t carry = 0;
  for (long i = 0; i < size; ++i) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, p + i, sizeof bits);
    carry |= (bits & kExponent) + kExponentUnit;
  }
  return (carry >> 63) == 0;
}

}  // namespace lvi::qp
