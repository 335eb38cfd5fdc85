// lvi_kernel_bench: the active-set method's dense KKT solve (docs/SOLVER.md, "Dense kernels:
// hand-written or Eigen") done two ways on the same data, in the same run:
//   hand   the hand-written kernels the solver uses (qp/dense_kernels.h): Cholesky of W,
//          X = L^-1 J', Householder QR with column pivoting of X, the KKT back-solve;
//   eigen  the same algorithm on Eigen without allocation: in-place Eigen::LLT on an
//          Eigen::Ref to storage of fixed maximum size, triangular solves, and
//          Eigen::ColPivHouseholderQR of fixed maximum size (threshold = the solver's
//          rank_tolerance), its Householder sequence applied to the right-hand side.
// Both solve  W x - J'y = f,  J x = g  (W symmetric positive definite, J full row rank) for
// random data of each size; the check is independent of both: the KKT residual of each answer,
// and the two answers' difference. Heap use is counted around every timed loop (the
// malloc-level counter of tests/common/malloc_counter.cc) and must be 0.
// Timing: batches of kBatch solves of one QP, steady_clock around the batch, the two paths'
// batches alternating; per-solve median and p99 over the batches (ns). Sizes: (6, 3) PUMA560, (7, 6) Panda, (17, 16) Panda with 10
// rows lifted (n + r, m + r), (20, 6).
//
// lvi_kernel_bench [--batches N] [--out FILE.json]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/QR>
#include <nlohmann/json.hpp>

#include "qp/dense_kernels.h"
#include "tests/common/malloc_counter.h"

namespace {

constexpr int kMax = 24;            // the largest size benchmarked
constexpr int kBatch = 20;          // solves per timed batch
constexpr double kRankTol = 1e-10;  // Settings::rank_tolerance's default

using MatF = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMax, kMax>;
using VecF = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMax, 1>;

struct Problem {
  Eigen::MatrixXd W, J;
  Eigen::VectorXd f, g;
};

Problem MakeProblem(int n, int m, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Problem p;
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a(i, j) = g(rng);
  p.W = a * a.transpose() + n * Eigen::MatrixXd::Identity(n, n);
  p.J.resize(m, n);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) p.J(i, j) = g(rng);
  p.f.resize(n);
  p.g.resize(m);
  for (int i = 0; i < n; ++i) p.f[i] = g(rng);
  for (int i = 0; i < m; ++i) p.g[i] = g(rng);
  return p;
}

// The hand-written path, the steps of LviSolver::KktFactor / KktBackSolve on all-free
// variables: row-major W (stride n), X column-major (column k at k * n).
struct Hand {
  std::vector<double> w, chol, xmat, tau, t, h, c, y;
  std::vector<int> perm;
  int n = 0, m = 0;
  Hand(const Problem& p) : n(static_cast<int>(p.W.rows())), m(static_cast<int>(p.J.rows())) {
    w.resize(n * n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) w[i * n + j] = p.W(i, j);
    chol.resize(n * n);
    xmat.resize(n * m);
    tau.resize(std::max(n, m) + 1);
    perm.resize(std::max(n, m) + 1);
    t.resize(n);
    h.resize(m);
    c.resize(m);
    y.resize(m);
  }
  bool Solve(const Problem& p, Eigen::VectorXd* x, Eigen::VectorXd* yo) {
    using namespace lvi::qp::dense;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b <= a; ++b) chol[a * n + b] = w[a * n + b];
    if (!Cholesky(chol.data(), n, n)) return false;
    for (int k = 0; k < m; ++k) {
      double* col = &xmat[static_cast<size_t>(k) * n];
      for (int a = 0; a < n; ++a) col[a] = p.J(k, a);
      ForwardSub(chol.data(), n, n, col);
    }
    const int r = PivotedQr(xmat.data(), n, m, n, kRankTol, tau.data(), perm.data());
    for (int a = 0; a < n; ++a) t[a] = p.f[a];
    ForwardSub(chol.data(), n, n, t.data());
    const double* xm = xmat.data();
    for (int j = 0; j < r; ++j) ApplyReflector(xm, n, n, tau.data(), j, t.data());
    for (int j = 0; j < r; ++j) {
      double s = p.g[perm[j]];
      for (int q = 0; q < j; ++q) s -= xm[static_cast<size_t>(j) * n + q] * h[q];
      h[j] = s / xm[static_cast<size_t>(j) * n + j];
    }
    for (int j = 0; j < r; ++j) {
      c[j] = h[j] - t[j];
      t[j] = h[j];
    }
    for (int j = r - 1; j >= 0; --j) {
      double s = c[j];
      for (int q = j + 1; q < r; ++q) s -= xm[static_cast<size_t>(q) * n + j] * c[q];
      c[j] = s / xm[static_cast<size_t>(j) * n + j];
    }
    for (int k = 0; k < m; ++k) y[k] = 0.0;
    for (int j = 0; j < r; ++j) y[perm[j]] = c[j];
    for (int j = r - 1; j >= 0; --j) ApplyReflector(xm, n, n, tau.data(), j, t.data());
    BackSub(chol.data(), n, n, t.data());
    for (int a = 0; a < n; ++a) (*x)[a] = t[a];
    for (int k = 0; k < m; ++k) (*yo)[k] = y[k];
    return true;
  }
};

// The Eigen path: the same algorithm, storage of fixed maximum size (no heap).
struct EigenPath {
  MatF w, l, x;
  VecF t, h, c, y;
  Eigen::ColPivHouseholderQR<MatF> qr;
  int n = 0, m = 0;
  EigenPath(const Problem& p)
      : w(p.W), l(p.W.rows(), p.W.cols()), x(p.W.rows(), p.J.rows()),
        qr(static_cast<int>(p.W.rows()), static_cast<int>(p.J.rows())),
        n(static_cast<int>(p.W.rows())), m(static_cast<int>(p.J.rows())) {
    qr.setThreshold(kRankTol);
    t.resize(n);
    h.resize(m);
    c.resize(m);
    y.resize(m);
  }
  bool Solve(const Problem& p, Eigen::VectorXd* xo, Eigen::VectorXd* yo) {
    l = w;
    Eigen::LLT<Eigen::Ref<MatF>> llt(l);  // in place on l
    if (llt.info() != Eigen::Success) return false;
    x = p.J.transpose();
    llt.matrixL().solveInPlace(x);
    qr.compute(x);
    const int r = static_cast<int>(qr.rank());
    t = p.f;
    llt.matrixL().solveInPlace(t);
    t.applyOnTheLeft(qr.householderQ().setLength(r).adjoint());
    const auto& R = qr.matrixR();
    for (int j = 0; j < r; ++j) h[j] = p.g[qr.colsPermutation().indices()[j]];
    R.topLeftCorner(r, r).transpose().triangularView<Eigen::Lower>().solveInPlace(h.head(r));
    c.head(r) = h.head(r) - t.head(r);
    t.head(r) = h.head(r);
    R.topLeftCorner(r, r).triangularView<Eigen::Upper>().solveInPlace(c.head(r));
    y.setZero();
    for (int j = 0; j < r; ++j) y[qr.colsPermutation().indices()[j]] = c[j];
    t.applyOnTheLeft(qr.householderQ().setLength(r));
    llt.matrixL().transpose().solveInPlace(t);
    *xo = t;
    *yo = y;
    return true;
  }
};

double KktResidual(const Problem& p, const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  const double s = (p.W * x - p.J.transpose() * y - p.f).cwiseAbs().maxCoeff();
  const double e = (p.J * x - p.g).cwiseAbs().maxCoeff();
  return std::max(s, e) / (1.0 + std::max(p.f.cwiseAbs().maxCoeff(), p.g.cwiseAbs().maxCoeff()));
}

struct Timing {
  double median_ns = 0.0, p99_ns = 0.0;
  long allocs = 0;
  double residual = 0.0;
};

// One batch of kBatch solves, ns per solve.
template <class Path>
double Batch(Path& path, const Problem& p, Eigen::VectorXd* x, Eigen::VectorXd* y) {
  volatile double sink = 0.0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < kBatch; ++k) {
    path.Solve(p, x, y);
    sink = sink + (*x)[0];
  }
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::nano>(t1 - t0).count() / kBatch;
}

void Summarise(std::vector<double>* per, Timing* t) {
  std::sort(per->begin(), per->end());
  t->median_ns = (*per)[per->size() / 2];
  t->p99_ns = (*per)[std::min(per->size() - 1, static_cast<size_t>(0.99 * per->size()))];
}

// Batches of the two paths alternate (hand, eigen, hand, ...), so that load changes on this
// shared machine hit both alike; heap use is counted over all of them.
void TimeBoth(Hand& hand, EigenPath& eig, const Problem& p, int batches, Timing* th, Timing* te) {
  Eigen::VectorXd x(p.W.rows()), y(p.J.rows());
  std::vector<double> ph(static_cast<size_t>(batches)), pe(static_cast<size_t>(batches));
  for (int b = 0; b < 100; ++b) {  // warm-up (caches, clock frequency), not recorded
    Batch(hand, p, &x, &y);
    Batch(eig, p, &x, &y);
  }
  lvi::test::ArmAllocCounter(true);
  for (int b = 0; b < batches; ++b) {
    ph[static_cast<size_t>(b)] = Batch(hand, p, &x, &y);
    pe[static_cast<size_t>(b)] = Batch(eig, p, &x, &y);
  }
  lvi::test::ArmAllocCounter(false);
  th->allocs = te->allocs = lvi::test::AllocCount();
  Summarise(&ph, th);
  Summarise(&pe, te);
  hand.Solve(p, &x, &y);
  th->residual = KktResidual(p, x, y);
  eig.Solve(p, &x, &y);
  te->residual = KktResidual(p, x, y);
}

}  // namespace

int main(int argc, char** argv) {
  int batches = 20000;
  std::string out;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf(
          "lvi_kernel_bench [--batches N] [--out FILE.json]\n"
          "  The KKT solve of the active-set method, hand-written kernels vs Eigen (LLT,\n"
          "  ColPivHouseholderQR) on fixed-maximum-size storage, same data, same run.\n"
          "  Per-solve median / p99 ns over N batches of %d solves of each (default N = 20000),\n"
          "  the two paths' batches alternating.\n",
          kBatch);
      return 0;
    } else if (a == "--batches" && i + 1 < argc) {
      batches = std::atoi(argv[++i]);
    } else if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else {
      std::fprintf(stderr, "lvi_kernel_bench: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  if (batches < 1) {
    std::fprintf(stderr, "lvi_kernel_bench: --batches must be >= 1\n");
    return 2;
  }
  const int sizes[][2] = {{6, 3}, {7, 6}, {17, 16}, {20, 6}};
  std::mt19937_64 rng(20);
  nlohmann::json j = nlohmann::json::array();
  std::printf("| n | m | hand median / p99 ns | eigen median / p99 ns | eigen / hand (median) | "
              "residual hand / eigen | max |x_hand - x_eigen| | heap allocs (both) |\n"
              "|---|---|---|---|---|---|---|---|\n");
  bool ok = true;
  for (const auto& s : sizes) {
    const Problem p = MakeProblem(s[0], s[1], rng);
    Hand hand(p);
    EigenPath eig(p);
    Timing th, te;
    TimeBoth(hand, eig, p, batches, &th, &te);
    Eigen::VectorXd xh(s[0]), yh(s[1]), xe(s[0]), ye(s[1]);
    hand.Solve(p, &xh, &yh);
    eig.Solve(p, &xe, &ye);
    const double dx = (xh - xe).cwiseAbs().maxCoeff();
    ok = ok && th.residual < 1e-12 && te.residual < 1e-12 && th.allocs == 0;
    std::printf("| %d | %d | %.0f / %.0f | %.0f / %.0f | %.2f | %.1e / %.1e | %.1e | %ld |\n",
                s[0], s[1], th.median_ns, th.p99_ns, te.median_ns, te.p99_ns,
                te.median_ns / th.median_ns, th.residual, te.residual, dx, th.allocs);
    j.push_back({{"n", s[0]}, {"m", s[1]}, {"hand_median_ns", th.median_ns},
                 {"hand_p99_ns", th.p99_ns}, {"eigen_median_ns", te.median_ns},
                 {"eigen_p99_ns", te.p99_ns}, {"hand_residual", th.residual},
                 {"eigen_residual", te.residual}, {"max_dx", dx}, {"allocs", th.allocs}});
  }
  if (!out.empty()) std::ofstream(out) << j.dump(2) << "\n";
  if (!ok) {
    std::fprintf(stderr, "lvi_kernel_bench: a residual above 1e-12 or a heap allocation\n");
    return 1;
  }
  return 0;
}
