#include "qp/schemes.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace lvi::qp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void CheckSize(const Eigen::VectorXd& v, int n, const char* what) {
  if (v.size() != n)
    throw std::invalid_argument(std::string("expected ") + std::to_string(n) + " entries in " +
                                what + ", got " + std::to_string(v.size()));
}

void CheckLimits(const JointLimits& limits, int n) {
  CheckSize(limits.q_min, n, "q_min");
  CheckSize(limits.q_max, n, "q_max");
  CheckSize(limits.qd_max, n, "qd_max");
  CheckSize(limits.qdd_max, n, "qdd_max");
}

// Product term: mu * (a - b) with infinities kept (a = +-inf gives +-inf).
double Pull(double mu, double target, double value) {
  if (std::isinf(target)) return target;
  return mu * (target - value);
}

}  // namespace

const char* ToString(Scheme scheme) { return kSchemeNames[static_cast<size_t>(scheme)]; }

Scheme ParseScheme(const std::string& name) {
  for (size_t i = 0; i < kSchemeNames.size(); ++i)
    if (name == kSchemeNames[i]) return static_cast<Scheme>(i);
  throw std::invalid_argument("unknown scheme '" + name + "'; expected one of: " + SchemeNameList());
}

std::string SchemeNameList() {
  std::string list;
  for (size_t i = 0; i < kSchemeNames.size(); ++i) {
    if (i > 0) list += ", ";
    list += kSchemeNames[i];
  }
  return list;
}

const char* ToString(JointLimitConversion conversion) {
  return conversion == JointLimitConversion::kCascaded ? "cascaded" : "paper";
}

JointLimitConversion ParseJointLimitConversion(const std::string& name) {
  if (name == "paper") return JointLimitConversion::kPaper;
  if (name == "cascaded") return JointLimitConversion::kCascaded;
  throw std::invalid_argument("unknown joint limit conversion '" + name +
                              "'; expected one of: paper, cascaded");
}

bool IsVelocityLevel(Scheme scheme) {
  return scheme == Scheme::kMke || scheme == Scheme::kMvn || scheme == Scheme::kPinvMvn;
}

bool IsConventional(Scheme scheme) {
  return scheme == Scheme::kConventionalMtn || scheme == Scheme::kPinvMan ||
         scheme == Scheme::kPinvMvn;
}

void CriticalPositions(double eta_p, double q_min, double q_max, double* crit_lower,
                       double* crit_upper) {
  if (std::isinf(q_min) || std::isinf(q_max)) {
    *crit_lower = q_min;
    *crit_upper = q_max;
    return;
  }
  if (q_min < 0.0 && 0.0 < q_max) {  // the paper's case, eq. (9) as written
    *crit_lower = eta_p * q_min;
    *crit_upper = eta_p * q_max;
    return;
  }
  const double c = 0.5 * (q_min + q_max);
  *crit_lower = c + eta_p * (q_min - c);
  *crit_upper = c + eta_p * (q_max - c);
}

void AccelerationBounds(const SchemeSettings& s, const JointLimits& limits,
                        const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                        Eigen::VectorXd& lower, Eigen::VectorXd& upper) {
  const int n = static_cast<int>(q.size());
  CheckLimits(limits, n);
  CheckSize(qd, n, "qd");
  if (lower.size() != n) lower.resize(n);
  if (upper.size() != n) upper.resize(n);
  const bool cascaded = s.joint_limit_conversion == JointLimitConversion::kCascaded;
  for (int i = 0; i < n; ++i) {
    double cl = 0.0, cu = 0.0;
    CriticalPositions(s.eta_p, limits.q_min[i], limits.q_max[i], &cl, &cu);
    const double pos_lower = Pull(s.mu_p, cl, q[i]);  // eq. (9)
    const double pos_upper = Pull(s.mu_p, cu, q[i]);
    if (cascaded) {
      // Position -> velocity bound (eq. 22's form) -> acceleration bound (eq. 10's form).
      const double v_lower = std::max(-limits.qd_max[i], pos_lower);
      const double v_upper = std::min(limits.qd_max[i], pos_upper);
      lower[i] = std::max({pos_lower, Pull(s.mu_v, v_lower, qd[i]), -limits.qdd_max[i]});
      upper[i] = std::min({pos_upper, Pull(s.mu_v, v_upper, qd[i]), limits.qdd_max[i]});
    } else {
      // eq. (14): max/min of eq. (9), eq. (10) and the acceleration limit.
      lower[i] = std::max({pos_lower, Pull(s.mu_v, -limits.qd_max[i], qd[i]),
                           -limits.qdd_max[i]});
      upper[i] = std::min({pos_upper, Pull(s.mu_v, limits.qd_max[i], qd[i]),
                           limits.qdd_max[i]});
    }
  }
}

void VelocityBounds(const SchemeSettings& s, const JointLimits& limits, const Eigen::VectorXd& q,
                    Eigen::VectorXd& lower, Eigen::VectorXd& upper) {
  const int n = static_cast<int>(q.size());
  CheckLimits(limits, n);
  if (lower.size() != n) lower.resize(n);
  if (upper.size() != n) upper.resize(n);
  for (int i = 0; i < n; ++i) {  // eq. (22)
    lower[i] = std::max(Pull(s.mu_p, limits.q_min[i], q[i]), -limits.qd_max[i]);
    upper[i] = std::min(Pull(s.mu_p, limits.q_max[i], q[i]), limits.qd_max[i]);
  }
}

void BuildQp(Scheme scheme, const SchemeSettings& s, const JointLimits& limits,
             const model::Data& data, const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
             const TaskReference& ref, QpProblem& qp) {
  const int n = static_cast<int>(data.H.rows());
  const int m = 3;
  CheckSize(q, n, "q");
  CheckSize(qd, n, "qd");
  CheckLimits(limits, n);
  if (data.J.rows() != m || data.J.cols() != n)
    throw std::invalid_argument("expected a 3 x " + std::to_string(n) + " Jacobian, got " +
                                std::to_string(data.J.rows()) + " x " +
                                std::to_string(data.J.cols()));
  const int r = TorqueRowCount(scheme, s, n);
  if (r > 0) CheckSize(limits.tau_max, n, "tau_max");
  if (qp.n() != n || qp.m() != m || qp.W.rows() != n || qp.J.rows() != m || qp.r() != r)
    qp.Resize(n, m, r);
  const Eigen::MatrixXd& H = data.H;
  switch (scheme) {
    case Scheme::kMtn:
    case Scheme::kConventionalMtn:  // W = H^2, b = H (c + g)   (eq. 11)
      for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
          double v = 0.0;
          for (int k = 0; k < n; ++k) v += H(i, k) * H(k, j);
          qp.W(i, j) = v;
        }
        double v = 0.0;
        for (int k = 0; k < n; ++k) v += H(i, k) * (data.c[k] + data.g[k]);
        qp.b[i] = v;
      }
      break;
    case Scheme::kIwt:  // W = H, b = c + g
      qp.W = H;
      qp.b = data.c + data.g;
      break;
    case Scheme::kMke:  // W = H, b = 0   (eq. 16)
      qp.W = H;
      qp.b.setZero();
      break;
    case Scheme::kMan:
    case Scheme::kMvn:
    case Scheme::kPinvMan:
    case Scheme::kPinvMvn:
      qp.W.setIdentity();
      qp.b.setZero();
      break;
  }
  if (s.self_motion_damping != 0.0 &&
      (scheme == Scheme::kMtn || scheme == Scheme::kIwt || scheme == Scheme::kMan)) {
    // b += lambda W qd (see SchemeSettings::self_motion_damping).
    for (int i = 0; i < n; ++i) {
      double v = 0.0;
      for (int j = 0; j < n; ++j) v += qp.W(i, j) * qd[j];
      qp.b[i] += s.self_motion_damping * v;
    }
  }
  qp.J = data.J;
  if (IsVelocityLevel(scheme)) {
    for (int k = 0; k < m; ++k) qp.d[k] = ref.rd[k] + s.kp * (ref.r[k] - data.p[k]);
  } else {
    for (int k = 0; k < m; ++k) {
      double jqd = 0.0;
      for (int j = 0; j < n; ++j) jqd += data.J(k, j) * qd[j];
      qp.d[k] = ref.rdd[k] + s.kd * (ref.rd[k] - jqd) + s.kp * (ref.r[k] - data.p[k]) -
                data.Jdot_qd[k];
    }
  }
  if (IsConventional(scheme)) {
    qp.xi_lower.setConstant(-kInf);
    qp.xi_upper.setConstant(kInf);
  } else if (IsVelocityLevel(scheme)) {
    VelocityBounds(s, limits, q, qp.xi_lower, qp.xi_upper);
  } else {
    AccelerationBounds(s, limits, q, qd, qp.xi_lower, qp.xi_upper);
  }
  // Torque rows: -tau_max - (c + g) <= H qdd <= tau_max - (c + g).
  for (int k = 0; k < r; ++k) {
    for (int j = 0; j < n; ++j) qp.A(k, j) = H(k, j);
    const double bias = data.c[k] + data.g[k];
    const double t = limits.tau_max[k];
    qp.a_lower[k] = std::isinf(t) ? -kInf : -t - bias;
    qp.a_upper[k] = std::isinf(t) ? kInf : t - bias;
  }
}

int TorqueRowCount(Scheme scheme, const SchemeSettings& settings, int n) {
  const bool qp_acc = scheme == Scheme::kMtn || scheme == Scheme::kIwt || scheme == Scheme::kMan;
  return settings.torque_rows && qp_acc ? n : 0;
}

void BuildQpDerivative(Scheme scheme, const SchemeSettings& s, const JointLimits& limits,
                       const model::Data& data, const Eigen::MatrixXd& Hdot,
                       const Eigen::MatrixXd& Jdot, const Eigen::VectorXd& q,
                       const Eigen::VectorXd& qd, const TaskReference& ref, QpData& dqp) {
  if (!IsVelocityLevel(scheme))
    throw std::invalid_argument(std::string("BuildQpDerivative: expected a velocity-level scheme, "
                                            "got ") + ToString(scheme));
  const int n = static_cast<int>(data.H.rows());
  const int m = 3;
  CheckSize(q, n, "q");
  CheckSize(qd, n, "qd");
  CheckLimits(limits, n);
  if (Hdot.rows() != n || Hdot.cols() != n || Jdot.rows() != m || Jdot.cols() != n)
    throw std::invalid_argument("expected Hdot " + std::to_string(n) + "x" + std::to_string(n) +
                                " and Jdot 3x" + std::to_string(n));
  if (dqp.W.rows() != n || dqp.J.rows() != m || dqp.d.size() != m) dqp.ResizeDerivative(n, m);
  if (scheme == Scheme::kMke) {
    dqp.W = Hdot;
  } else {
    dqp.W.setZero();
  }
  dqp.b.setZero();
  dqp.J = Jdot;
  for (int k = 0; k < m; ++k) {
    double jqd = 0.0;
    for (int j = 0; j < n; ++j) jqd += data.J(k, j) * qd[j];
    dqp.d[k] = ref.rdd[k] + s.kp * (ref.rd[k] - jqd);
  }
  for (int i = 0; i < n; ++i) {
    dqp.xi_lower[i] = 0.0;
    dqp.xi_upper[i] = 0.0;
    if (IsConventional(scheme)) continue;
    // eq. (22): the position term moves with q (d/dt = -mu_p qd); the velocity limit is fixed.
    const double pl = Pull(s.mu_p, limits.q_min[i], q[i]);
    const double pu = Pull(s.mu_p, limits.q_max[i], q[i]);
    if (std::isfinite(pl) && pl > -limits.qd_max[i]) dqp.xi_lower[i] = -s.mu_p * qd[i];
    if (std::isfinite(pu) && pu < limits.qd_max[i]) dqp.xi_upper[i] = -s.mu_p * qd[i];
  }
}

void DirectionalDerivatives(const model::Model& model, model::Data& scratch, int frame_id,
                            const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                            Eigen::MatrixXd& jdot_pose, Eigen::MatrixXd& Hdot,
                            Eigen::MatrixXd& Jdot) {
  const int n = model.nq;
  if (Jdot.rows() != 3 || Jdot.cols() != n) Jdot.resize(3, n);
  model::ComputeAll(model, scratch, frame_id, q, qd);
  model::MassMatrixDerivative(model, scratch, qd, Hdot);
  model::PoseJacobianDerivative(model, scratch, frame_id, qd, jdot_pose);
  Jdot = jdot_pose.topRows<3>();
}

PseudoinverseSolver::PseudoinverseSolver(int n, int m)
    : n_(n), m_(m), w_llt_(n), s_llt_(m), winv_jt_(n, m), s_(m, m), winv_b_(n), rhs_(m),
      x_(n), y_(m) {
  if (n < 1 || m < 0 || m > n)
    throw std::invalid_argument("PseudoinverseSolver: expected 0 <= m <= n and n >= 1, got n = " +
                                std::to_string(n) + ", m = " + std::to_string(m));
  x_.setZero();
  y_.setZero();
}

const Eigen::VectorXd& PseudoinverseSolver::Solve(const QpProblem& qp) {
  if (qp.n() != n_ || qp.m() != m_ || qp.W.rows() != n_ || qp.W.cols() != n_ ||
      qp.J.rows() != m_ || qp.J.cols() != n_)
    throw std::invalid_argument("PseudoinverseSolver: expected a QP with n = " +
                                std::to_string(n_) + ", m = " + std::to_string(m_) + ", got n = " +
                                std::to_string(qp.n()) + ", m = " + std::to_string(qp.m()));
  w_llt_.compute(qp.W);
  if (w_llt_.info() != Eigen::Success) throw std::invalid_argument("W is not positive definite");
  // W^-1 J' and W^-1 b.
  winv_jt_ = qp.J.transpose();
  w_llt_.solveInPlace(winv_jt_);
  winv_b_ = qp.b;
  w_llt_.solveInPlace(winv_b_);
  double trace = 0.0;
  for (int k = 0; k < m_; ++k) {
    for (int l = 0; l < m_; ++l) {
      double v = 0.0;
      for (int j = 0; j < n_; ++j) v += qp.J(k, j) * winv_jt_(j, l);
      s_(k, l) = v;
    }
    trace += s_(k, k);
    double r = qp.d[k];
    for (int j = 0; j < n_; ++j) r += qp.J(k, j) * winv_b_[j];
    rhs_[k] = r;
  }
  // Damping keeps a singular J (rank < m) from breaking the factorisation.
  const double damp = 1e-15 * std::max(trace, 1e-300);
  for (int k = 0; k < m_; ++k) s_(k, k) += damp;
  s_llt_.compute(s_);
  y_ = rhs_;
  s_llt_.solveInPlace(y_);
  for (int i = 0; i < n_; ++i) {
    double v = -winv_b_[i];
    for (int k = 0; k < m_; ++k) v += winv_jt_(i, k) * y_[k];
    x_[i] = v;
  }
  return x_;
}

SchemeBuilder::SchemeBuilder(const model::Model& model, int frame_id, Scheme scheme,
                             const SchemeSettings& settings)
    : model_(model),
      frame_id_(frame_id),
      scheme_(scheme),
      settings_(settings),
      limits_(JointLimits::FromModel(model)),
      scratch_(model),
      hdot_(model.nq, model.nq),
      jdot_(3, model.nq),
      jdot_pose_(6, model.nq) {
  CheckLimits(limits_, model.nq);
  if (!(settings.eta_p > 0.0 && settings.eta_p < 1.0))
    throw std::invalid_argument("expected eta_p in (0, 1), got " + std::to_string(settings.eta_p));
  if (!(settings.mu_p > 0.0) || !(settings.mu_v > 0.0))
    throw std::invalid_argument("expected mu_p > 0 and mu_v > 0, got " +
                                std::to_string(settings.mu_p) + ", " +
                                std::to_string(settings.mu_v));
}

void SchemeBuilder::Build(const model::Data& data, const Eigen::VectorXd& q,
                          const Eigen::VectorXd& qd, const TaskReference& ref,
                          QpProblem& qp) const {
  BuildQp(scheme_, settings_, limits_, data, q, qd, ref, qp);
}

void SchemeBuilder::BuildDerivative(const model::Data& data, const Eigen::VectorXd& q,
                                    const Eigen::VectorXd& qd, const TaskReference& ref,
                                    QpData& dqp) {
  DirectionalDerivatives(model_, scratch_, frame_id_, q, qd, jdot_pose_, hdot_, jdot_);
  BuildQpDerivative(scheme_, settings_, limits_, data, hdot_, jdot_, q, qd, ref, dqp);
}

}  // namespace lvi::qp
