#include "qp/distance_rows.h"

#include <cmath>

namespace lvi::qp {

DistanceTerms Distance(const Eigen::Vector3d& p, const Eigen::MatrixXd& J,
                       const Eigen::VectorXd& thetadot, const Sphere& sphere, double margin) {
  DistanceTerms t;
  const Eigen::Vector3d v = p - sphere.center;
  const double len = v.norm();
  if (len > 0.0) t.normal = v / len;
  t.distance = len - sphere.radius - margin;
  if (thetadot.size() == J.cols()) {
    double rate = 0.0;
    for (int j = 0; j < J.cols(); ++j)
      rate += (t.normal[0] * J(0, j) + t.normal[1] * J(1, j) + t.normal[2] * J(2, j)) * thetadot[j];
    t.rate = rate;
  }
  return t;
}

namespace {
void NormalRow(const Eigen::Vector3d& nrm, const Eigen::MatrixXd& J,
               RowRef a) {
  for (int j = 0; j < J.cols(); ++j) a[j] = nrm[0] * J(0, j) + nrm[1] * J(1, j) + nrm[2] * J(2, j);
}
}  // namespace

double VelocityDistanceRow(const Eigen::Vector3d& p, const Eigen::MatrixXd& J,
                           const Sphere& sphere, double margin, double k,
                           RowRef a) {
  const DistanceTerms t = Distance(p, J, Eigen::VectorXd(), sphere, margin);
  NormalRow(t.normal, J, a);
  return -k * t.distance;
}

double AccelerationDistanceRow(const Eigen::Vector3d& p, const Eigen::MatrixXd& J,
                               const Eigen::Vector3d& Jdot_qd, const Eigen::VectorXd& thetadot,
                               const Sphere& sphere, double margin, double k1, double k2,
                               RowRef a) {
  const DistanceTerms t = Distance(p, J, thetadot, sphere, margin);
  NormalRow(t.normal, J, a);
  return -k1 * t.rate - k2 * t.distance - t.normal.dot(Jdot_qd);
}

}  // namespace lvi::qp
