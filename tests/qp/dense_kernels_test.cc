// The active-set solver's Cholesky and triangular solves (qp/dense_kernels.h) with reciprocal
// pivots: Cholesky stores inv_diag[j] = 1 / L_jj, ForwardSub / BackSub multiply by it (or, given
// nullptr, divide by L_ii: both modes are checked).
//
// Oracle, independent of the kernels: the residuals of L L' = A, L v = r and L' v = r computed
// in long double, against the backward-error bounds of the textbook algorithms (Higham,
// "Accuracy and Stability of Numerical Algorithms", Thms. 8.5 and 10.3):
//   |A - L L'| <= gamma_{k+1} |L| |L'|,   |r - L v| <= gamma_{k+1} |L| |v|   (componentwise),
// with gamma_j = j u / (1 - j u), u = eps / 2; a product by a rounded reciprocal is one more
// rounding than a quotient (Cholesky's column update has always multiplied by it), so the
// bounds here use gamma_{k+2}. Sizes 1..10 cover the
// compile-time instantiations (1..8, dense::WithFixedSize) and the runtime path above them.
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "qp/dense_kernels.h"

namespace lvi::qp::dense {
namespace {

constexpr long double kU = std::numeric_limits<double>::epsilon() / 2.0L;

long double Gamma(int j) { return j * kU / (1.0L - j * kU); }

// A random symmetric positive definite k x k matrix (row-major, stride ld): B B' + 1e-2 I with
// B standard normal (condition up to ~1e3-1e4 at these sizes).
std::vector<double> RandomSpd(std::mt19937& rng, int k, int ld) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<double> b(static_cast<size_t>(k * k)), a(static_cast<size_t>(k * ld), 0.0);
  for (double& v : b) v = g(rng);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      double s = i == j ? 1e-2 : 0.0;
      for (int p = 0; p < k; ++p) s += b[i * k + p] * b[j * k + p];
      a[i * ld + j] = s;
    }
  return a;
}

TEST(DenseKernelsTest, ReciprocalPivotSolvesMeetTheBackwardErrorBounds) {
  std::mt19937 rng(20261225);
  std::normal_distribution<double> g(0.0, 1.0);
  int cases = 0;
  for (int k = 1; k <= 10; ++k) {
    for (int rep = 0; rep < 20; ++rep) {
      const int ld = k + rep % 3;  // a stride wider than k, as the solver's (stride n)
      const std::vector<double> a0 = RandomSpd(rng, k, ld);
      std::vector<double> l = a0, inv(static_cast<size_t>(k), 0.0);
      const bool ok = WithFixedSize(
          k, [&](auto kc) { return Cholesky<decltype(kc)::value>(l.data(), k, ld, inv.data()); });
      ASSERT_TRUE(ok) << "k " << k << " rep " << rep;
      auto L = [&](int i, int j) -> long double { return j <= i ? l[i * ld + j] : 0.0L; };
      for (int j = 0; j < k; ++j)
        ASSERT_EQ(inv[j], 1.0 / l[j * ld + j]) << "k " << k << " pivot " << j;  // the contract
      for (int i = 0; i < k; ++i)
        for (int j = 0; j <= i; ++j) {
          long double s = a0[i * ld + j], bound = 0.0L;
          for (int p = 0; p <= j; ++p) {
            s -= L(i, p) * L(j, p);
            bound += std::fabs(L(i, p) * L(j, p));
          }
          EXPECT_LE(std::fabs(s), Gamma(k + 2) * bound) << "A - LL' k " << k << " (" << i << "," << j << ")";
        }
      std::vector<double> r(static_cast<size_t>(k)), v(static_cast<size_t>(k));
      for (double& x : r) x = g(rng);
      // Both modes of the solves: by the reciprocals (phase 0) and dividing (inv_diag = nullptr).
      const double* iv = rep % 2 == 0 ? inv.data() : nullptr;
      // L v = r.
      v = r;
      WithFixedSize(k, [&](auto kc) { ForwardSub<decltype(kc)::value>(l.data(), iv, k, ld, v.data()); });
      for (int i = 0; i < k; ++i) {
        long double s = r[i], bound = 0.0L;
        for (int p = 0; p <= i; ++p) {
          s -= L(i, p) * v[p];
          bound += std::fabs(L(i, p) * v[p]);
        }
        EXPECT_LE(std::fabs(s), Gamma(k + 2) * bound) << "L v = r, k " << k << " row " << i;
      }
      // L' v = r.
      v = r;
      WithFixedSize(k, [&](auto kc) { BackSub<decltype(kc)::value>(l.data(), iv, k, ld, v.data()); });
      for (int i = 0; i < k; ++i) {
        long double s = r[i], bound = 0.0L;
        for (int p = i; p < k; ++p) {
          s -= L(p, i) * v[p];
          bound += std::fabs(L(p, i) * v[p]);
        }
        EXPECT_LE(std::fabs(s), Gamma(k + 2) * bound) << "L' v = r, k " << k << " row " << i;
      }
      ++cases;
    }
  }
  EXPECT_EQ(cases, 200);
}

}  // namespace
}  // namespace lvi::qp::dense
