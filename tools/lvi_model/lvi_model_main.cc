// lvi_model --urdf FILE --frame NAME --q a,b,... [--qd a,b,...]
// Prints one JSON object: p, J (rows), Jdot_qd, H (rows), c, g, cond_H (2-norm).
// Any error: one line on stderr, exit status 2.
#include <cerrno>
#include <cstdlib>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include "common/paths/paths.h"
#include "model/arm_model.h"

namespace lvi::tools {
namespace {

// "a,b,c" -> vector; throws naming the flag and the bad element.
Eigen::VectorXd ParseList(const std::string& text, const std::string& flag) {
  std::vector<double> values;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = text.find(',', start);
    const std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const std::size_t b = item.find_first_not_of(" \t");
    const std::size_t e = item.find_last_not_of(" \t");
    const std::string trimmed = b == std::string::npos ? "" : item.substr(b, e - b + 1);
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(trimmed.c_str(), &end);
    if (trimmed.empty() || end != trimmed.c_str() + trimmed.size() || errno == ERANGE) {
      throw model::ModelError(flag + ": expected a comma-separated list of numbers, got \"" +
                              text + "\" (bad element \"" + trimmed + "\")");
    }
    values.push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

nlohmann::json Rows(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json List(const Eigen::VectorXd& v) {
  nlohmann::json out = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

int Run(int argc, char** argv) {
  CLI::App app{
      "Evaluate the arm model at one state and print one JSON object with p, J (rows), "
      "Jdot_qd, H (rows), c, g and cond_H (2-norm condition number of H). Units: SI; "
      "positions and Jacobians in the URDF base frame; H includes the rotor inertia G^2 Jm."};
  app.name("lvi_model");
  std::string urdf = lvi::paths::DefaultUrdf();
  std::string frame = "wrist_center";
  std::string q_text, qd_text;
  app.add_option("--urdf", urdf, "robot description (URDF)")->capture_default_str();
  app.add_option("--frame", frame, "frame whose position, J and Jdot*qd are printed")
      ->capture_default_str();
  app.add_option("--q", q_text, "joint positions, rad, comma-separated (default: zeros)")
      ->allow_extra_args(false);
  app.add_option("--qd", qd_text, "joint velocities, rad/s, comma-separated (default: zeros)")
      ->allow_extra_args(false);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::cout << app.help();
    return 0;
  } catch (const CLI::ParseError& e) {
    std::cerr << "lvi_model: " << e.what() << " (see --help)\n";
    return 2;
  }

  const model::Model m = model::LoadUrdfFile(urdf);
  const int frame_id = m.FrameId(frame);
  const Eigen::VectorXd q = q_text.empty() ? Eigen::VectorXd::Zero(m.nq) : ParseList(q_text, "--q");
  const Eigen::VectorXd qd =
      qd_text.empty() ? Eigen::VectorXd::Zero(m.nq) : ParseList(qd_text, "--qd");
  model::Data d(m);
  model::ComputeAll(m, d, frame_id, q, qd);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(d.H);
  const Eigen::VectorXd& s = svd.singularValues();

  nlohmann::json out;
  out["p"] = List(d.p);
  out["J"] = Rows(d.J);
  out["Jdot_qd"] = List(d.Jdot_qd);
  out["H"] = Rows(d.H);
  out["c"] = List(d.c);
  out["g"] = List(d.g);
  out["cond_H"] = s[0] / s[s.size() - 1];
  std::cout << out.dump() << "\n";
  return 0;
}

// One line: newlines in a message would break the one-line contract.
std::string OneLine(std::string text) {
  for (char& ch : text) {
    if (ch == '\n' || ch == '\r') ch = ' ';
  }
  return text;
}

}  // namespace
}  // namespace lvi::tools

int main(int argc, char** argv) {
  try {
    return lvi::tools::Run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "lvi_model: " << lvi::tools::OneLine(e.what()) << "\n";
  } catch (...) {
    std::cerr << "lvi_model: unknown error\n";
  }
  return 2;
}
