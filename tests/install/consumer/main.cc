// Consumer of the installed lvictl package: loads the installed PUMA560 URDF, builds the MVN
// QP for a task velocity at the paper's start configuration, solves it with the default solver,
// and checks the solution against the QP's own conditions; then loads the installed paper
// scenario through the controller core. Usage: consumer <prefix>/share/lvictl. Exit 0 = pass.
#include <cmath>
#include <cstdio>
#include <string>

#include <Eigen/Core>

#include "controller/control/scenario.h"
#include "qp/lvi_solver.h"
#include "qp/schemes.h"
#include "model/arm_model.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer DATA_DIR\n");
    return 2;
  }
  const std::string data = argv[1];
  try {
    namespace qp = lvi::qp;
    const lvi::model::Model model = lvi::model::LoadUrdfFile(data + "/models/puma560/puma560.urdf");
    const int frame = model.FrameId("wrist_center");
    lvi::model::Data d(model);
    Eigen::VectorXd q(model.nq), qd = Eigen::VectorXd::Zero(model.nq);
    q << 0.0, M_PI / 4, -5 * M_PI / 6, 0.0, 0.0, 0.0;
    lvi::model::ComputeAll(model, d, frame, q, qd);

    qp::SchemeBuilder builder(model, frame, qp::ParseScheme("mvn"));
    qp::TaskReference ref;
    ref.r = d.p;
    ref.rd = Eigen::Vector3d(-0.05, 0.05, 0.0);  // m/s
    qp::QpProblem problem;
    builder.Build(d, q, qd, ref, problem);
    qp::LviSolver solver(model.nq, 3);
    const qp::Info& info = solver.Solve(problem);
    const Eigen::VectorXd& x = solver.x();
    // Independent checks: the task equation J x = rd holds and x lies in the box.
    const double task_err = (d.J * x - ref.rd).lpNorm<Eigen::Infinity>();
    double box_err = 0.0;
    for (int i = 0; i < model.nq; ++i) {
      box_err = std::fmax(box_err, std::fmax(problem.xi_lower[i] - x[i], x[i] - problem.xi_upper[i]));
    }
    std::printf("consumer: nq=%d status=%s |Jx-rd|=%.3g box=%.3g\n", model.nq,
                qp::ToString(info.status), task_err, box_err);
    if (model.nq != 6 || info.status != qp::Status::kSolved || !(task_err < 1e-9) || !(box_err <= 1e-12)) {
      return 1;
    }

    const lvi::control::Scenario s = lvi::control::LoadScenarioFile(data + "/scenarios/paper.toml");
    const lvi::model::Model sm = lvi::control::LoadScenarioModel(s);
    std::printf("consumer: scenario %s, %d joints, urdf %s\n", s.name.c_str(), sm.nq, s.urdf.c_str());
    return sm.nq == 6 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
