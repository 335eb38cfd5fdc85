// The diagonal-W path of the active-set solver's KKT solves (qp/dense_kernels.h:
// CholeskyDiagonal, DiagonalSub, LowerIsPositiveZero; LviSolver::KktFactor takes it when W_FF
// has +0 off its diagonal, e.g. MAN's and MVN's W = I) gives the same bits as the general
// kernels.
//
// Oracles: (1) the general kernels themselves (Cholesky, ForwardSub, BackSub) on the same
// diagonal matrices and right-hand sides, compared bit for bit, signed zeros included (the
// right-hand sides carry +0 and -0 among values of both signs, so the general kernels' -0 ->
// +0 rule is exercised, and counted); (2) for whole solves, the same QP with -0 in place of
// W's +0 off-diagonal entries (the same matrix, but not the +0 pattern: LviSolver takes the
// general path): both warm-started sequences must give the same statuses, iteration counts
// and values of x and y, and each solved answer must pass the LVI residual written from its
// definition (qp_test_util.h).
//
// Also ForwardSubMany (several right-hand sides row by row, KktFactor's X = L^-1 J_F') against
// ForwardSub on each vector, bit for bit.
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "qp/dense_kernels.h"
#include "qp/lvi_solver.h"
#include "tests/qp/qp_test_util.h"

namespace lvi::qp {
namespace {

bool SameBits(const double* a, const double* b, int count) {
  return std::memcmp(a, b, sizeof(double) * static_cast<size_t>(count)) == 0;
}

// One case of size k, stride ld: general kernels on a copy, diagonal ones on another.
// Returns false (with a message) on any difference; counts zeros the general path re-signed.
template <int K>
bool CompareCase(const std::vector<double>& a0, const std::vector<double>& v0, int k, int ld,
                 int* resigned) {
  std::vector<double> ag = a0, ad = a0, fg = v0, fd = v0, bg = v0, bd = v0;
  const bool okg = dense::Cholesky<K>(ag.data(), k, ld);
  const bool okd = dense::CholeskyDiagonal<K>(ad.data(), k, ld);
  EXPECT_EQ(okg, okd) << "k " << k;
  if (okg != okd) return false;
  if (!okg) return true;
  for (int i = 0; i < k; ++i) {
    EXPECT_TRUE(SameBits(&ag[i * ld + i], &ad[i * ld + i], 1)) << "k " << k << " pivot " << i;
    for (int c = 0; c < i; ++c) EXPECT_TRUE(ag[i * ld + c] == 0.0 && !std::signbit(ag[i * ld + c]));
  }
  dense::ForwardSub<K>(ag.data(), k, ld, fg.data());
  dense::DiagonalSub<K>(ad.data(), k, ld, fd.data());
  dense::BackSub<K>(ag.data(), k, ld, bg.data());
  dense::DiagonalSub<K, true>(ad.data(), k, ld, bd.data());
  for (int i = 0; i < k; ++i) {
    const bool was_negative_zero = v0[i] == 0.0 && std::signbit(v0[i]);
    *resigned += was_negative_zero && !std::signbit(fg[i]);
    *resigned += was_negative_zero && !std::signbit(bg[i]);
  }
  const bool same = SameBits(fg.data(), fd.data(), k) && SameBits(bg.data(), bd.data(), k);
  EXPECT_TRUE(same) << "k " << k;
  return same;
}

TEST(DiagonalKernelsTest, DiagonalKernelsAreTheGeneralKernelsBitForBit) {
  std::mt19937 rng(20261225);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 5);
  int resigned = 0, failed_factors = 0, cases = 0;
  for (int k = 1; k <= 10; ++k) {
    for (int rep = 0; rep < 200; ++rep) {
      const int ld = k + rep % 3;
      std::vector<double> a(static_cast<size_t>(ld * k + k), 0.0);  // +0 off the diagonal
      for (int i = 0; i < k; ++i) {
        const int c = kind(rng);
        a[i * ld + i] = c == 0 ? 1.0 : (c == 1 && rep % 50 == 0 ? 1e-16 : std::exp(3.0 * normal(rng)));
      }
      std::vector<double> v(static_cast<size_t>(k));
      for (int i = 0; i < k; ++i) {
        const int c = kind(rng);
        v[i] = c == 0 ? 0.0 : (c == 1 ? -0.0 : normal(rng));
      }
      ++cases;
      const bool ok = dense::WithFixedSize(k, [&](auto kc) {
        constexpr int K = decltype(kc)::value;
        return CompareCase<K>(a, v, k, ld, &resigned) && CompareCase<0>(a, v, k, ld, &resigned);
      });
      ASSERT_TRUE(ok) << "k " << k << " rep " << rep;
      std::vector<double> probe = a;
      failed_factors += !dense::Cholesky<0>(probe.data(), k, ld);
    }
  }
  // The cases exercised the signed-zero rule and the pivot floor, not only plain values.
  EXPECT_GT(resigned, 100);
  EXPECT_GT(failed_factors, 0);
  EXPECT_LT(failed_factors, cases / 10);
}

TEST(DiagonalKernelsTest, ForwardSubManyIsForwardSubPerVectorBitForBit) {
  std::mt19937 rng(1225);
  std::normal_distribution<double> normal(0.0, 1.0);
  int factored = 0;
  for (int k = 1; k <= 11; ++k) {
    for (int count = 1; count <= 7; ++count) {
      const int ld = k + 1, stride = k + 2;
      // A random SPD matrix (B B' + k I), factorised by the general Cholesky.
      std::vector<double> b(static_cast<size_t>(k * k)), a(static_cast<size_t>(k * ld), 0.0);
      for (double& v : b) v = normal(rng);
      for (int i = 0; i < k; ++i)
        for (int j = 0; j < k; ++j) {
          double s = i == j ? k : 0.0;
          for (int p = 0; p < k; ++p) s += b[i * k + p] * b[j * k + p];
          a[i * ld + j] = s;
        }
      ASSERT_TRUE(dense::Cholesky<0>(a.data(), k, ld));
      ++factored;
      std::vector<double> v(static_cast<size_t>(count * stride));
      for (double& x : v) x = normal(rng);
      std::vector<double> one = v, many = v, many_fixed = v;
      for (int c = 0; c < count; ++c) dense::ForwardSub<0>(a.data(), k, ld, one.data() + c * stride);
      dense::ForwardSubMany<0>(a.data(), k, ld, many.data(), count, stride);
      dense::WithFixedSize(k, [&](auto kc) {
        dense::ForwardSubMany<decltype(kc)::value>(a.data(), k, ld, many_fixed.data(), count, stride);
      });
      ASSERT_TRUE(SameBits(one.data(), many.data(), count * stride)) << "k " << k << " count " << count;
      ASSERT_TRUE(SameBits(one.data(), many_fixed.data(), count * stride)) << "k " << k << " count " << count;
      // And it solved the system: L v = the right-hand side, to rounding.
      for (int c = 0; c < count; ++c)
        for (int i = 0; i < k; ++i) {
          double s = 0.0;
          for (int p = 0; p <= i; ++p) s += a[i * ld + p] * many[c * stride + p];
          ASSERT_NEAR(s, v[c * stride + i], 1e-12 * (1.0 + std::abs(v[c * stride + i]))) << k;
        }
    }
  }
  EXPECT_EQ(factored, 11 * 7);
}

TEST(DiagonalKernelsTest, PositiveZeroPatternIsExact) {
  const int k = 4, ld = 5;
  const int idx[] = {0, 2, 3, 4};
  std::vector<double> a(static_cast<size_t>(ld * ld), 0.0);
  for (int i = 0; i < ld; ++i) a[i * ld + i] = 2.0;
  a[1 * ld + 0] = 7.0;  // row 1 / column 1 are not picked by idx
  a[0 * ld + 2] = 7.0;  // upper triangle: not read
  EXPECT_TRUE(dense::LowerIsPositiveZero<0>(a.data(), k, ld, idx));
  EXPECT_TRUE(dense::LowerIsPositiveZero<4>(a.data(), k, ld, idx));
  for (double bad : {-0.0, 1e-300, -1e-300}) {
    std::vector<double> b = a;
    b[4 * ld + 3] = bad;
    EXPECT_FALSE(dense::LowerIsPositiveZero<0>(b.data(), k, ld, idx)) << bad;
    EXPECT_FALSE(dense::LowerIsPositiveZero<4>(b.data(), k, ld, idx)) << bad;
  }
}

TEST(DiagonalKernelsTest, DiagonalWSolvesAsTheGeneralPath) {
  Settings s;
  s.time_cap_us = 0.0;  // deterministic
  int solved = 0, ticks = 0, with_bounds = 0;
  for (int n = 1; n <= 10; ++n) {
    for (int m = 0; m < n && m <= 4; ++m) {
      for (int seed = 0; seed < 3; ++seed) {
        std::mt19937 rng(static_cast<unsigned>(7000 + 100 * n + 10 * m + seed));
        testing::KnownQp k = testing::MakeKnownQp(rng, n, m, 1e2, (n + 1) / 3, n / 3, 0);
        QpProblem qp = k.qp;
        std::uniform_real_distribution<double> diag(0.2, 5.0);
        qp.W.setZero();
        for (int i = 0; i < n; ++i) qp.W(i, i) = seed == 0 ? 1.0 : diag(rng);  // seed 0: W = I
        QpProblem neg = qp;
        for (int i = 0; i < n; ++i)
          for (int j = 0; j < n; ++j)
            if (i != j) neg.W(i, j) = -0.0;
        LviSolver fast(n, m, s), general(n, m, s);
        std::normal_distribution<double> noise(0.0, 0.3);
        for (int t = 0; t < 12; ++t) {
          for (int i = 0; i < n; ++i) neg.b[i] = qp.b[i] += noise(rng);
          for (int e = 0; e < m; ++e) neg.d[e] = qp.d[e] += 0.1 * noise(rng);
          const Info a = fast.Solve(qp);
          const Info b = general.Solve(neg);
          ++ticks;
          ASSERT_EQ(a.status, b.status) << "n " << n << " m " << m << " seed " << seed << " tick " << t;
          ASSERT_EQ(a.iterations, b.iterations) << "n " << n << " m " << m << " tick " << t;
          for (int i = 0; i < n; ++i) ASSERT_EQ(fast.x()[i], general.x()[i]) << "n " << n << " i " << i;
          for (int e = 0; e < m; ++e) ASSERT_EQ(fast.y()[e], general.y()[e]) << "n " << n << " e " << e;
          if (a.status == Status::kSolved) {
            ++solved;
            with_bounds += a.active_bounds > 0;
            EXPECT_LE(testing::LviResidual(qp, fast.x(), fast.y()), 1e-8) << "n " << n << " tick " << t;
          }
        }
      }
    }
  }
  EXPECT_GE(solved, ticks / 2);
  EXPECT_GE(with_bounds, solved / 4);
}

}  // namespace
}  // namespace lvi::qp
