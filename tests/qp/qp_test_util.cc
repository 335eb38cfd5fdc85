// Definitions of tests/qp/qp_test_util.h (compiled once into lvi_qp_test_support).
#include "tests/qp/qp_test_util.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Dense>

namespace lvi::qp::testing {

double LviResidual(const QpProblem& qp, const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  const Eigen::VectorXd gx = qp.W * x - qp.J.transpose() * y + qp.b;
  const Eigen::VectorXd gy = qp.J * x - qp.d;
  double r = gy.size() > 0 ? gy.cwiseAbs().maxCoeff() : 0.0;
  for (int i = 0; i < qp.n(); ++i) {
    const double p = std::clamp(x[i] - gx[i], qp.xi_lower[i], qp.xi_upper[i]);
    r = std::max(r, std::abs(x[i] - p));
  }
  return r;
}

KnownQp MakeKnownQp(std::mt19937& rng, int n, int m, double cond, int n_lower, int n_upper,
                    int n_degenerate) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  KnownQp k;
  k.qp.Resize(n, m);
  Eigen::MatrixXd a(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) a(i, j) = u(rng);
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(a);
  const Eigen::MatrixXd qm = qr.householderQ();
  Eigen::VectorXd ev(n);
  for (int i = 0; i < n; ++i) ev[i] = std::pow(cond, n == 1 ? 0.0 : double(i) / (n - 1));
  // A diagonal spread as well as a rotated one (Jacobi scaling removes only the former).
  Eigen::VectorXd sd(n);
  for (int i = 0; i < n; ++i) sd[i] = std::exp(1.5 * u(rng));
  k.qp.W = sd.asDiagonal() * (qm * ev.asDiagonal() * qm.transpose()) * sd.asDiagonal();
  k.qp.W = 0.5 * (k.qp.W + k.qp.W.transpose()).eval();
  k.qp.W /= k.qp.W.cwiseAbs().maxCoeff();  // entries <= 1: the residual is computable to 1e-15
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < n; ++j) k.qp.J(i, j) = u(rng);
  k.x.resize(n);
  k.y.resize(m);
  for (int i = 0; i < n; ++i) k.x[i] = u(rng);
  for (int i = 0; i < m; ++i) k.y[i] = 3.0 * u(rng);
  Eigen::VectorXd nu = Eigen::VectorXd::Zero(n);
  std::vector<int> idx(n);
  for (int i = 0; i < n; ++i) idx[i] = i;
  std::shuffle(idx.begin(), idx.end(), rng);
  for (int i = 0; i < n; ++i) {
    const double w = 0.5 + std::abs(u(rng));
    k.qp.xi_lower[i] = k.x[i] - w;
    k.qp.xi_upper[i] = k.x[i] + w;
  }
  for (int a2 = 0; a2 < n_lower + n_upper && a2 < n; ++a2) {
    const int i = idx[a2];
    const bool deg = a2 < n_degenerate;
    const double mag = deg ? 0.0 : (0.1 + std::abs(u(rng))) * k.qp.W(i, i);
    if (a2 < n_lower) {
      k.qp.xi_lower[i] = k.x[i];
      nu[i] = mag;  // >= 0 at a lower bound
    } else {
      k.qp.xi_upper[i] = k.x[i];
      nu[i] = -mag;  // <= 0 at an upper bound
    }
  }
  // Stationarity: W x + b - J' y = nu.
  k.qp.b = nu - k.qp.W * k.x + k.qp.J.transpose() * k.y;
  k.qp.d = k.qp.J * k.x;
  return k;
}

}  // namespace lvi::qp::testing
