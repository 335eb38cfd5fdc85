#pragma once
// The dense kernels of the active-set method's KKT solves (lvi_solver.cc), on raw buffers the
// caller sized once: no allocation, no exceptions. Kept hand-written rather than Eigen's LLT /
// ColPivHouseholderQR because they are faster at the sizes the controller solves (n <= ~20);
// the measured comparison is lvi_kernel_bench (bench/qp/kernel_bench.cc), docs/SOLVER.md
// "Dense kernels: hand-written or Eigen".
//
// Each kernel takes an optional compile-time size K (template argument; 0 = the runtime size
// only). With K > 0 the runtime size must equal K; the loops then have constant trip counts the
// compiler unrolls (LviSolver dispatches once per factorisation on the free count, K <= kFixedMax = 12). The
// arithmetic is the same expressions in the same order either way, so the results are the same
// bits (no reassociation: the project builds without -ffast-math and without FMA contraction).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <type_traits>
#include <utility>

namespace lvi::qp::dense {

// The largest size with a compile-time instantiation of the kernels (WithFixedSize).
constexpr int kFixedMax = 12;

// Calls f(std::integral_constant<int, K>()) with K = k when 1 <= k <= kFixedMax, else K = 0
// (runtime size): one switch per factorisation, the kernels below then take K.
template <typename F>
decltype(auto) WithFixedSize(int k, F&& f) {
  switch (k) {
    case 1: return f(std::integral_constant<int, 1>());
    case 2: return f(std::integral_constant<int, 2>());
    case 3: return f(std::integral_constant<int, 3>());
    case 4: return f(std::integral_constant<int, 4>());
    case 5: return f(std::integral_constant<int, 5>());
    case 6: return f(std::integral_constant<int, 6>());
    case 7: return f(std::integral_constant<int, 7>());
    case 8: return f(std::integral_constant<int, 8>());
    case 9: return f(std::integral_constant<int, 9>());
    case 10: return f(std::integral_constant<int, 10>());
    case 11: return f(std::integral_constant<int, 11>());
    case 12: return f(std::integral_constant<int, 12>());
    default: return f(std::integral_constant<int, 0>());
  }
}
static_assert(kFixedMax == 12, "WithFixedSize's cases");

// The Cholesky kernels' pivot floor: 1e-13 times the largest diagonal entry of the leading
// k x k block of a (row stride ld).
inline double PivotFloor(const double* a, int k, int ld) {
  double dmax = 0.0;
  for (int i = 0; i < k; ++i) dmax = std::max(dmax, a[i * ld + i]);
  return 1e-13 * dmax;
}

// In-place Cholesky of the leading k x k block of a (row stride `ld`), lower triangle.
// Returns false if a pivot is not safely positive (relative to the largest diagonal).
template <int K = 0>
inline bool Cholesky(double* a, int k_runtime, int ld) {
  const int k = K > 0 ? K : k_runtime;
  const double floor = PivotFloor(a, k, ld);
  for (int j = 0; j < k; ++j) {
    double s = a[j * ld + j];
    for (int p = 0; p < j; ++p) s -= a[j * ld + p] * a[j * ld + p];
    if (!(s > floor)) return false;
    const double l = std::sqrt(s);
    a[j * ld + j] = l;
    const double inv = 1.0 / l;
    for (int i = j + 1; i < k; ++i) {
      double t = a[i * ld + j];
      for (int p = 0; p < j; ++p) t -= a[i * ld + p] * a[j * ld + p];
      a[i * ld + j] = t * inv;
    }
  }
  return true;
}

// Solves L v = r in place (L lower, k x k, stride ld).
template <int K = 0>
inline void ForwardSub(const double* l, int k_runtime, int ld, double* v) {
  const int k = K > 0 ? K : k_runtime;
  for (int i = 0; i < k; ++i) {
    double s = v[i];
    for (int p = 0; p < i; ++p) s -= l[i * ld + p] * v[p];
    v[i] = s / l[i * ld + i];
  }
}

// ForwardSub on `count` vectors at once (vector c at v + c * stride), row by row: each
// vector's operations are ForwardSub's, in its order (the same bits), but the vectors'
// independent division chains interleave instead of running one after the other.
template <int K = 0>
inline void ForwardSubMany(const double* l, int k_runtime, int ld, double* v, int count,
                           int stride) {
  const int k = K > 0 ? K : k_runtime;
  for (int i = 0; i < k; ++i) {
    const double* li = l + i * ld;
    for (int c = 0; c < count; ++c) {
      double* vc = v + static_cast<size_t>(c) * stride;
      double s = vc[i];
      for (int p = 0; p < i; ++p) s -= li[p] * vc[p];
      vc[i] = s / li[i];
    }
  }
}

// Solves L' v = r in place.
template <int K = 0>
inline void BackSub(const double* l, int k_runtime, int ld, double* v) {
  const int k = K > 0 ? K : k_runtime;
  for (int i = k - 1; i >= 0; --i) {
    double s = v[i];
    for (int p = i + 1; p < k; ++p) s -= l[p * ld + i] * v[p];
    v[i] = s / l[i * ld + i];
  }
}

// The three kernels above for a matrix whose lower off-diagonal entries are all +0 (bit
// pattern zero: a diagonal W_FF, e.g. W = I): the same bits, without the serial chain. In
// Cholesky such a column's update subtracts only +0 * +0 and scales +0, so L = diag(sqrt(a_jj))
// with +0 below it; in ForwardSub / BackSub every term l_ip v_p is then a zero whose sign is
// v_p's, and subtracting zeros changes v_i only when v_i is itself zero: a -0 becomes +0 once
// any term is -0, i.e. once any v_p already solved (their signs are those of the quotients'
// numerators, l_pp > 0) has its sign bit set. The divisions are then independent of each other.
// The caller must check the +0 pattern (LviSolver::KktFactor); l's off-diagonal entries are
// neither read nor written. Same floor test and return value as Cholesky.
template <int K = 0>
inline bool CholeskyDiagonal(double* a, int k_runtime, int ld) {
  const int k = K > 0 ? K : k_runtime;
  const double floor = PivotFloor(a, k, ld);
  for (int j = 0; j < k; ++j) {
    if (!(a[j * ld + j] > floor)) return false;
    a[j * ld + j] = std::sqrt(a[j * ld + j]);
  }
  return true;
}

// ForwardSub (Reverse = false) or BackSub (true) for CholeskyDiagonal's factor.
template <int K = 0, bool Reverse = false>
inline void DiagonalSub(const double* l, int k_runtime, int ld, double* v) {
  const int k = K > 0 ? K : k_runtime;
  bool negative_term = false;  // some v_p solved before v_i has its sign bit set
  for (int c = 0; c < k; ++c) {
    const int i = Reverse ? k - 1 - c : c;
    double s = v[i];
    if (negative_term && s == 0.0) s = 0.0;  // -0 - (-0) = +0
    negative_term |= std::signbit(s);
    v[i] = s / l[i * ld + i];
  }
}

// True when the lower off-diagonal entries of the k x k block of a (row stride ld) picked by
// idx (a[idx[r] * ld + idx[c]], c < r) are all +0: CholeskyDiagonal / DiagonalSub then apply.
template <int K = 0>
inline bool LowerIsPositiveZero(const double* a, int k_runtime, int ld, const int* idx) {
  const int k = K > 0 ? K : k_runtime;
  for (int r = 1; r < k; ++r)
    for (int c = 0; c < r; ++c) {
      const double v = a[idx[r] * ld + idx[c]];
      if (v != 0.0 || std::signbit(v)) return false;
    }
  return true;
}

// Householder QR with column pivoting of the rows x cols column-major matrix a (column j at
// a + j * ld): a P = Q R. R is left in the upper triangle, the Householder vectors (unit
// leading entry implicit) below it, their coefficients in tau, and perm[j] is the original
// index of column j. Stops at the first pivot whose remaining column norm is not above
// rank_tol times the first pivot's; returns that numerical rank (0 for a zero matrix).
// K: the compile-time row count (0 = rows_runtime).
template <int K = 0>
inline int PivotedQr(double* a, int rows_runtime, int cols, int ld, double rank_tol, double* tau,
                     int* perm) {
  const int rows = K > 0 ? K : rows_runtime;
  for (int j = 0; j < cols; ++j) perm[j] = j;
  const int kmax = std::min(rows, cols);
  double first = 0.0;
  for (int j = 0; j < kmax; ++j) {
    int best = j;
    double bn = -1.0;
    for (int c = j; c < cols; ++c) {
      const double* col = a + static_cast<size_t>(c) * ld;
      double s = 0.0;
      for (int i = j; i < rows; ++i) s += col[i] * col[i];
      if (s > bn) {
        bn = s;
        best = c;
      }
    }
    bn = std::sqrt(bn);
    if (j == 0) first = bn;
    if (!(bn > 0.0) || !(bn > rank_tol * first)) return j;
    if (best != j) {
      double* cj = a + static_cast<size_t>(j) * ld;
      double* cb = a + static_cast<size_t>(best) * ld;
      for (int i = 0; i < rows; ++i) std::swap(cj[i], cb[i]);
      std::swap(perm[j], perm[best]);
    }
    double* x = a + static_cast<size_t>(j) * ld;
    const double alpha = x[j];
    const double beta = alpha >= 0.0 ? -bn : bn;
    tau[j] = (beta - alpha) / beta;
    const double scale = 1.0 / (alpha - beta);
    for (int i = j + 1; i < rows; ++i) x[i] *= scale;
    x[j] = beta;
    for (int c = j + 1; c < cols; ++c) {
      double* col = a + static_cast<size_t>(c) * ld;
      double s = col[j];
      for (int i = j + 1; i < rows; ++i) s += x[i] * col[i];
      s *= tau[j];
      col[j] -= s;
      for (int i = j + 1; i < rows; ++i) col[i] -= s * x[i];
    }
  }
  return kmax;
}

// v <- H_j v for the reflector j of PivotedQr (H_j = I - tau_j v_j v_j'); K as PivotedQr's.
template <int K = 0>
inline void ApplyReflector(const double* a, int rows_runtime, int ld, const double* tau, int j,
                           double* v) {
  const int rows = K > 0 ? K : rows_runtime;
  const double* x = a + static_cast<size_t>(j) * ld;
  double s = v[j];
  for (int i = j + 1; i < rows; ++i) s += x[i] * v[i];
  s *= tau[j];
  v[j] -= s;
  for (int i = j + 1; i < rows; ++i) v[i] -= s * x[i];
}

}  // namespace lvi::qp::dense
