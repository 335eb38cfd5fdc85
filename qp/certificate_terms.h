#pragma once
// The certificate (certificate.h) from terms a solver has computed already: for LviSolver's
// Residual, which sums W x, J'y and J x for its own acceptance test, so that the certificate
// of an accepted answer costs O(n) more instead of a second pass over W and J. Internal to
// qp/ (certificate.cc, lvi_solver.cc).

#include <Eigen/Core>

#include "qp/certificate.h"
#include "qp/qp_problem.h"

namespace lvi::qp {

// The terms Certify computes from (x, y) for a QP without rows (r = 0), for a solver that has
// them already (LviSolver::Residual): pscale = max(|x|, |J x|, |d|), pfloor = max_k of
// |d_k| + sum_j |J_kj x_j|, primal = max(box violation, |J x - d|), dscale = max(|W x|, |b|,
// |J'y|), dfloor = max_i of |b_i| + sum_j |W_ij x_j| + sum_k |J_ki y_k|, and nu (n entries)
// = b + W x - J'y accumulated term by term in that order (b, then j = 0.., then k = 0..).
// CertifyFromTerms(qp, x, terms, ...) is then Certify(qp, x, y, {}, ...) bit for bit.
struct CertificateTerms {
  double pscale = 0.0, pfloor = 0.0, primal = 0.0, dscale = 0.0, dfloor = 0.0;
  const double* nu = nullptr;
};
Certificate CertifyFromTerms(const QpProblem& qp, const Eigen::VectorXd& x,
                             const CertificateTerms& terms, double eps_abs, double eps_rel);

}  // namespace lvi::qp
