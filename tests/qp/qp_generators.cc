// Definitions of tests/qp/qp_generators.h (compiled once into lvi_qp_test_support).
#include "tests/qp/qp_generators.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Dense>

namespace lvi::qp::testing {

const char* ToString(HardClass c) {
  switch (c) {
    case HardClass::kRandom: return "random";
    case HardClass::kRankDeficient: return "rank_deficient";
    case HardClass::kIllConditioned: return "ill_conditioned";
    case HardClass::kDegenerate: return "degenerate";
    case HardClass::kEdgeOfReach: return "edge_of_reach";
    case HardClass::kInfeasible: return "infeasible";
    case HardClass::kInverted: return "inverted";
  }
  return "unknown";
}

}  // namespace lvi::qp::testing

namespace lvi::qp::testing::gen_detail {

Eigen::MatrixXd RandomOrthogonal(std::mt19937& rng, int k) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd a(k, k);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) a(i, j) = g(rng);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  return qr.householderQ();
}

Eigen::MatrixXd RandomW(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double cond = std::pow(10.0, 3.0 * u(rng));
  const Eigen::MatrixXd q = RandomOrthogonal(rng, n);
  Eigen::VectorXd ev(n), sd(n);
  for (int i = 0; i < n; ++i) {
    ev[i] = std::pow(cond, n == 1 ? 0.0 : double(i) / (n - 1));
    sd[i] = std::exp(1.0 * (2.0 * u(rng) - 1.0));
  }
  Eigen::MatrixXd w = sd.asDiagonal() * (q * ev.asDiagonal() * q.transpose()) * sd.asDiagonal();
  w = 0.5 * (w + w.transpose()).eval();
  return w / w.cwiseAbs().maxCoeff();
}

Eigen::MatrixXd JWithCond(std::mt19937& rng, int m, int n, double cond) {
  const Eigen::MatrixXd u = RandomOrthogonal(rng, m), v = RandomOrthogonal(rng, n);
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(m, n);
  const int k = std::min(m, n);
  for (int i = 0; i < k; ++i) s(i, i) = std::pow(cond, k == 1 ? 0.0 : -double(i) / (k - 1));
  return u * s * v.transpose();
}

}  // namespace lvi::qp::testing::gen_detail

namespace lvi::qp::testing {

GeneratedQp GenerateHardQp(HardClass c, std::mt19937& rng, int n, int m) {
  using namespace gen_detail;
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  if (n < 0) n = 2 + static_cast<int>(u01(rng) * 9.0) % 9;  // 2..10
  if (m < 0) m = 1 + static_cast<int>(u01(rng) * 6.0) % std::min(6, n - 1);
  if (c == HardClass::kRankDeficient && m < 2) m = std::min(2, n);
  GeneratedQp g;
  QpProblem& qp = g.qp;
  qp.Resize(n, m);
  qp.W = RandomW(rng, n);
  Eigen::VectorXd x0(n);
  for (int i = 0; i < n; ++i) {
    x0[i] = u(rng);
    qp.xi_lower[i] = x0[i] - (0.1 + u01(rng));
    qp.xi_upper[i] = x0[i] + (0.1 + u01(rng));
  }
  for (int i = 0; i < n; ++i) qp.b[i] = 2.0 * u(rng);
  g.rank_j = std::min(m, n);
  switch (c) {
    case HardClass::kRandom:
    case HardClass::kEdgeOfReach:
    case HardClass::kInfeasible:
    case HardClass::kInverted:
      for (int k = 0; k < m; ++k)
        for (int j = 0; j < n; ++j) qp.J(k, j) = u(rng);
      break;
    case HardClass::kRankDeficient: {
      const int r = 1 + static_cast<int>(u01(rng) * (m - 1)) % (m - 1);  // 1..m-1
      if (u01(rng) < 0.3) {  // repeated rows (exactly dependent in floating point)
        for (int k = 0; k < r; ++k)
          for (int j = 0; j < n; ++j) qp.J(k, j) = u(rng);
        for (int k = r; k < m; ++k) qp.J.row(k) = (u01(rng) < 0.5 ? 1.0 : -2.0) * qp.J.row(k % r);
      } else {
        Eigen::MatrixXd a(m, r), bm(r, n);
        for (int i = 0; i < m; ++i)
          for (int j = 0; j < r; ++j) a(i, j) = u(rng);
        for (int i = 0; i < r; ++i)
          for (int j = 0; j < n; ++j) bm(i, j) = u(rng);
        qp.J = a * bm;
      }
      g.rank_j = r;
      break;
    }
    case HardClass::kIllConditioned:
      g.cond_j = std::pow(10.0, 4.0 + 4.0 * u01(rng));
      qp.J = JWithCond(rng, m, n, g.cond_j);
      break;
    case HardClass::kDegenerate: {
      for (int k = 0; k < m; ++k)
        for (int j = 0; j < n; ++j) qp.J(k, j) = u(rng);
      // k > n - m active bounds at x* (the working set cannot hold them all independently).
      const int kmin = n - m + 1;
      const int k_act = kmin + static_cast<int>(u01(rng) * (n - kmin + 1)) % (n - kmin + 1);
      std::vector<int> idx(n);
      for (int i = 0; i < n; ++i) idx[i] = i;
      std::shuffle(idx.begin(), idx.end(), rng);
      Eigen::VectorXd nu = Eigen::VectorXd::Zero(n), y(m);
      for (int k = 0; k < m; ++k) y[k] = 3.0 * u(rng);
      for (int a = 0; a < k_act; ++a) {
        const int i = idx[a];
        const bool lower = u01(rng) < 0.5;
        const double mag = u01(rng) < 0.3 ? 0.0 : 0.05 + u01(rng);  // some degenerate (zero)
        if (lower) {
          qp.xi_lower[i] = x0[i];
          nu[i] = mag;
        } else {
          qp.xi_upper[i] = x0[i];
          nu[i] = -mag;
        }
      }
      qp.b = nu - qp.W * x0 + qp.J.transpose() * y;
      g.has_x = true;
      g.x = x0;
      break;
    }
  }
  if (c == HardClass::kDegenerate) {
    qp.d = qp.J * x0;
    return g;
  }
  if (c == HardClass::kEdgeOfReach || c == HardClass::kInfeasible) {
    // Vertex maximising c'J x over the box: J x_v is on the boundary of the reachable set.
    Eigen::VectorXd dir(m);
    for (int k = 0; k < m; ++k) dir[k] = u(rng);
    dir.normalize();
    const Eigen::VectorXd jc = qp.J.transpose() * dir;
    Eigen::VectorXd xv(n), xc(n);
    for (int i = 0; i < n; ++i) {
      xv[i] = jc[i] >= 0.0 ? qp.xi_upper[i] : qp.xi_lower[i];
      xc[i] = 0.5 * (qp.xi_lower[i] + qp.xi_upper[i]);
    }
    const Eigen::VectorXd dv = qp.J * xv;
    if (c == HardClass::kEdgeOfReach) {
      const double deltas[] = {0.0, 1e-12, 1e-9, 1e-6, 1e-3};
      const double delta = deltas[static_cast<int>(u01(rng) * 5.0) % 5];
      qp.d = qp.J * (xc + (1.0 - delta) * (xv - xc));  // a box point: feasible
    } else {
      // dir'd > max over the box of dir'J x = dir'dv: no box point meets J x = d.
      const double rel = std::pow(10.0, -6.0 + 6.0 * u01(rng));
      qp.d = dv + rel * (1.0 + dv.norm()) * dir;
      g.feasible = false;
    }
    return g;
  }
  if (c == HardClass::kInverted) {
    const int ninv = 1 + (n > 2 && u01(rng) < 0.5 ? 1 : 0);
    std::vector<int> idx(n);
    for (int i = 0; i < n; ++i) idx[i] = i;
    std::shuffle(idx.begin(), idx.end(), rng);
    for (int a = 0; a < ninv; ++a) {
      const int i = idx[a];
      const double mid = qp.xi_lower[i] + 0.5 * (qp.xi_upper[i] - qp.xi_lower[i]) * u01(rng) * 2.0;
      const double gap = 0.01 + 0.5 * u01(rng);
      qp.xi_lower[i] = mid + gap;
      qp.xi_upper[i] = mid - gap;
      x0[i] = mid;
      g.inverted.push_back(i);
    }
    std::sort(g.inverted.begin(), g.inverted.end());
    // The remaining problem is feasible only if J's free part can absorb it: keep x0 inside.
    for (int i = 0; i < n; ++i)
      if (!std::binary_search(g.inverted.begin(), g.inverted.end(), i))
        x0[i] = std::clamp(x0[i], qp.xi_lower[i], qp.xi_upper[i]);
  }
  qp.d = qp.J * x0;
  return g;
}

const char* ToString(RowClass c) {
  switch (c) {
    case RowClass::kSemidefinite: return "semidefinite";
    case RowClass::kNullSpacePd: return "null_space_pd";
    case RowClass::kOneSidedRows: return "one_sided_rows";
    case RowClass::kHalfAbsentBox: return "half_absent_box";
    case RowClass::kDuplicateRows: return "duplicate_rows";
    case RowClass::kInfeasibleRows: return "infeasible_rows";
    case RowClass::kUnbounded: return "unbounded";
  }
  return "unknown";
}

GeneratedQp GenerateRowClassQp(RowClass c, std::mt19937& rng) {
  using namespace gen_detail;
  std::uniform_real_distribution<double> u(-1.0, 1.0), u01(0.0, 1.0);
  const int n = 3 + static_cast<int>(u01(rng) * 6.0) % 6;        // 3..8
  const int m = 1 + static_cast<int>(u01(rng) * (n - 2)) % (n - 2);  // 1..n-2
  int r = 1 + static_cast<int>(u01(rng) * 4.0) % 4;               // 1..4
  if (c == RowClass::kNullSpacePd || c == RowClass::kUnbounded) r = 0;
  GeneratedQp g;
  QpProblem& qp = g.qp;
  qp.Resize(n, m, r);
  Eigen::VectorXd x0(n);
  for (int i = 0; i < n; ++i) {
    x0[i] = u(rng);
    qp.xi_lower[i] = x0[i] - (0.1 + u01(rng));
    qp.xi_upper[i] = x0[i] + (0.1 + u01(rng));
    qp.b[i] = 2.0 * u(rng);
  }
  for (int k = 0; k < m; ++k)
    for (int j = 0; j < n; ++j) qp.J(k, j) = u(rng);
  qp.W = RandomW(rng, n);
  // Rows around A x0: lower side, upper side or both, offsets so that some are active.
  auto place_row = [&](int k, int kind) {
    const double ax = qp.A.row(k).dot(x0);
    const double lo = ax - 0.3 * u01(rng) + (u01(rng) < 0.3 ? 0.2 : 0.0);
    const double hi = ax + 0.3 * u01(rng) - (u01(rng) < 0.3 ? 0.2 : 0.0);
    qp.a_lower[k] = kind == 1 ? (u01(rng) < 0.5 ? -1e20 : -std::numeric_limits<double>::infinity()) : std::min(lo, ax);
    qp.a_upper[k] = kind == -1 ? (u01(rng) < 0.5 ? 1e20 : std::numeric_limits<double>::infinity()) : std::max(hi, ax);
  };
  for (int k = 0; k < r; ++k)
    for (int j = 0; j < n; ++j) qp.A(k, j) = u(rng);
  switch (c) {
    case RowClass::kSemidefinite: {
      const int rank = 1 + static_cast<int>(u01(rng) * (n - 1)) % (n - 1);  // 1..n-1
      Eigen::MatrixXd bm(n, rank);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < rank; ++j) bm(i, j) = u(rng);
      qp.W = bm * bm.transpose();
      qp.W /= std::max(1e-300, qp.W.cwiseAbs().maxCoeff());
      for (int k = 0; k < r; ++k) place_row(k, 0);
      break;
    }
    case RowClass::kNullSpacePd: {
      Eigen::FullPivLU<Eigen::MatrixXd> lu(qp.J);
      const Eigen::MatrixXd nb = lu.kernel();  // n x (n - m)
      Eigen::MatrixXd mix(nb.cols(), nb.cols());
      for (int i = 0; i < mix.rows(); ++i)
        for (int j = 0; j < mix.cols(); ++j) mix(i, j) = u(rng) + (i == j ? 2.0 : 0.0);
      const Eigen::MatrixXd nn = nb * mix;
      qp.W = nn * nn.transpose();
      qp.W /= std::max(1e-300, qp.W.cwiseAbs().maxCoeff());
      for (int i = 0; i < n; ++i) {
        qp.xi_lower[i] = u01(rng) < 0.5 ? -1e20 : -std::numeric_limits<double>::infinity();
        qp.xi_upper[i] = 1e20;
      }
      break;
    }
    case RowClass::kOneSidedRows:
      for (int k = 0; k < r; ++k) place_row(k, u01(rng) < 0.5 ? -1 : 1);
      break;
    case RowClass::kHalfAbsentBox:
      for (int i = 0; i < n; ++i) {
        if (u01(rng) < 0.5) qp.xi_lower[i] = -1e20;
        else qp.xi_upper[i] = 1e20;
      }
      for (int k = 0; k < r; ++k) place_row(k, 0);
      break;
    case RowClass::kDuplicateRows: {
      if (m >= 2) qp.J.row(m - 1) = -2.0 * qp.J.row(0);  // rank-deficient J
      for (int k = 0; k < r; ++k) place_row(k, k % 3 == 2 ? -1 : 0);
      if (r >= 2) {
        const double f = u01(rng) < 0.5 ? 1.0 : 3.0;  // the same row, or scaled
        qp.A.row(r - 1) = f * qp.A.row(0);
        qp.a_lower[r - 1] = f * qp.a_lower[0];
        qp.a_upper[r - 1] = f * qp.a_upper[0];
      }
      if (r >= 3) {  // a zero row that holds
        qp.A.row(1).setZero();
        qp.a_lower[1] = -0.5;
        qp.a_upper[1] = 1e20;
      }
      break;
    }
    case RowClass::kInfeasibleRows: {
      for (int k = 0; k < r; ++k) place_row(k, 0);
      const int i = static_cast<int>(u01(rng) * n) % n;
      qp.A.row(0) = Eigen::RowVectorXd::Unit(n, i);
      qp.a_lower[0] = qp.xi_upper[i] + 0.01 + u01(rng);  // x_i beyond its upper bound
      qp.a_upper[0] = u01(rng) < 0.5 ? 1e20 : qp.a_lower[0] + 1.0;
      g.feasible = false;
      break;
    }
    case RowClass::kUnbounded: {
      // v in null(J); W = B B' with B' v = 0; b'v < 0; the box open (1e20) along v's support.
      Eigen::FullPivLU<Eigen::MatrixXd> lu(qp.J);
      const Eigen::MatrixXd nb = lu.kernel();
      Eigen::VectorXd v = nb.col(0);
      v /= v.cwiseAbs().maxCoeff();
      const Eigen::MatrixXd p = Eigen::MatrixXd::Identity(n, n) - v * v.transpose() / v.squaredNorm();
      Eigen::MatrixXd bm(n, n - 1);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n - 1; ++j) bm(i, j) = u(rng);
      const Eigen::MatrixXd pb = p * bm;
      qp.W = pb * pb.transpose();
      qp.W /= std::max(1e-300, qp.W.cwiseAbs().maxCoeff());
      if (qp.b.dot(v) > -0.1) qp.b -= (qp.b.dot(v) + 0.1 + u01(rng)) * v / v.squaredNorm();
      for (int i = 0; i < n; ++i) {
        if (std::abs(v[i]) > 1e-12) {
          qp.xi_lower[i] = -1e20;
          qp.xi_upper[i] = 1e20;
        }
      }
      g.bounded = false;
      break;
    }
  }
  qp.d = qp.J * x0;
  return g;
}

}  // namespace lvi::qp::testing
