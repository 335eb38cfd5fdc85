// lvi_qp [FILE]            one QP as JSON from FILE or stdin -> one JSON result on stdout
// lvi_qp --batch FILE.jsonl  one QP per line, each warm-started from the last -> one line each
//
// Input: {"W": [[..],..], "b": [..], "J": [[..],..], "d": [..], "lower": [..], "upper": [..],
//         "A": [[..],..], "a_lower": [..], "a_upper": [..]}
// ("lower"/"upper"/"a_lower"/"a_upper" may hold null, or any value at or beyond +-1e20, for
// no bound; "J"/"d" may be
// empty: m = 0; "A", "a_lower", "a_upper" are optional (all three or none): inequality rows
// a_lower <= A x <= a_upper, r = rows of A).
// Output: {"x": [..], "y": [..], "lambda": [..] (rows' multipliers; [] without rows),
//          "status": "solved"|..., "iterations": N, "certified": bool (the certificate,
//          qp/certificate.h), "relative_residual": r, "kkt_residual": r, "solve_us": t}
// --method active_set (default) | projection | network: the solver (qp/solver.h); "discrete",
// the old name of active_set, is refused with a line that says so.
// Errors (bad JSON, an unknown key, wrong dimensions, W not symmetric or not positive
// semidefinite, NaN/Inf, a lower limit above its upper one, anything the library reports as
// invalid_input): one line on stderr, exit status 2 (lvi::cli::RunMain).
#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>
#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "common/cli/run_main.h"
#include "qp/solver.h"

namespace {

using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double Number(const json& v, const std::string& what, bool bound) {
  if (bound && v.is_null())
    return what.rfind("lower", 0) == 0 || what.rfind("a_lower", 0) == 0 ? -kInf : kInf;
  if (!v.is_number()) throw InputError(what + " is not a number");
  const double x = v.get<double>();
  if (!std::isfinite(x)) throw InputError(what + " is not finite");
  if (bound && x <= -1e300) return -kInf;
  if (bound && x >= 1e300) return kInf;
  return x;
}

Eigen::VectorXd Vector(const json& j, const char* key, int expected, bool bound = false) {
  if (!j.contains(key)) throw InputError(std::string("missing \"") + key + "\"");
  const json& v = j[key];
  if (!v.is_array()) throw InputError(std::string("\"") + key + "\" is not an array");
  if (expected >= 0 && static_cast<int>(v.size()) != expected)
    throw InputError(std::string("\"") + key + "\": expected " + std::to_string(expected) +
                     " entries, got " + std::to_string(v.size()));
  Eigen::VectorXd out(v.size());
  for (size_t i = 0; i < v.size(); ++i)
    out[i] = Number(v[i], std::string(key) + "[" + std::to_string(i) + "]", bound);
  return out;
}

Eigen::MatrixXd Matrix(const json& j, const char* key, int rows, int cols) {
  if (!j.contains(key)) throw InputError(std::string("missing \"") + key + "\"");
  const json& v = j[key];
  if (!v.is_array()) throw InputError(std::string("\"") + key + "\" is not an array of rows");
  if (rows >= 0 && static_cast<int>(v.size()) != rows)
    throw InputError(std::string("\"") + key + "\": expected " + std::to_string(rows) +
                     " rows, got " + std::to_string(v.size()));
  Eigen::MatrixXd out(v.size(), cols);
  for (size_t r = 0; r < v.size(); ++r) {
    if (!v[r].is_array() || static_cast<int>(v[r].size()) != cols)
      throw InputError(std::string("\"") + key + "\" row " + std::to_string(r) + ": expected " +
                       std::to_string(cols) + " entries");
    for (int c = 0; c < cols; ++c)
      out(r, c) = Number(v[r][c], std::string(key) + "[" + std::to_string(r) + "][" +
                                      std::to_string(c) + "]", false);
  }
  return out;
}

lvi::qp::QpProblem Parse(const json& j) {
  if (!j.is_object()) throw InputError("expected a JSON object with W, b, J, d, lower, upper");
  for (auto it = j.begin(); it != j.end(); ++it) {
    static const char* const kKeys[] = {"W", "b", "J", "d", "lower", "upper", "A", "a_lower", "a_upper"};
    bool known = false;
    for (const char* k : kKeys) known |= it.key() == k;
    if (!known)
      throw InputError("unknown key \"" + it.key() +
                       "\" (expected W, b, J, d, lower, upper, A, a_lower, a_upper)");
  }
  const Eigen::VectorXd b = Vector(j, "b", -1);
  const int n = static_cast<int>(b.size());
  if (n < 1) throw InputError("\"b\": expected at least 1 entry");
  const Eigen::VectorXd d = Vector(j, "d", -1);
  const int m = static_cast<int>(d.size());
  const int rows_given = j.contains("A") + j.contains("a_lower") + j.contains("a_upper");
  if (rows_given != 0 && rows_given != 3)
    throw InputError("inequality rows need all of \"A\", \"a_lower\", \"a_upper\"");
  const int r = rows_given == 3 && j["A"].is_array() ? static_cast<int>(j["A"].size()) : 0;
  lvi::qp::QpProblem qp(n, m, r);
  if (rows_given == 3) {
    qp.A = Matrix(j, "A", r, n);
    qp.a_lower = Vector(j, "a_lower", r, true);
    qp.a_upper = Vector(j, "a_upper", r, true);
    for (int k = 0; k < r; ++k)
      if (qp.a_lower[k] == kInf || qp.a_upper[k] == -kInf)
        throw InputError("row " + std::to_string(k) + ": a_lower = +inf or a_upper = -inf");
  }
  qp.b = b;
  qp.d = d;
  qp.W = Matrix(j, "W", n, n);
  qp.J = Matrix(j, "J", m, n);
  qp.xi_lower = Vector(j, "lower", n, true);
  qp.xi_upper = Vector(j, "upper", n, true);
  const double scale = std::max(1.0, qp.W.cwiseAbs().maxCoeff());
  for (int row = 0; row < n; ++row)
    for (int c = row + 1; c < n; ++c)
      if (std::abs(qp.W(row, c) - qp.W(c, row)) > 1e-12 * scale)
        throw InputError("\"W\" is not symmetric: W[" + std::to_string(row) + "][" +
                         std::to_string(c) + "] != W[" + std::to_string(c) + "][" +
                         std::to_string(row) + "]");
  // Convex: W positive semidefinite (its smallest eigenvalue not below -1e-12 |W|).
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(qp.W, Eigen::EigenvaluesOnly);
  if (eig.eigenvalues()[0] < -1e-12 * scale)
    throw InputError("\"W\" is not positive semidefinite (smallest eigenvalue " +
                     std::to_string(eig.eigenvalues()[0]) + ")");
  return qp;
}

json Result(const lvi::qp::Solver& s, const std::string& where) {
  const auto& info = s.info();
  if (info.status == lvi::qp::Status::kInvalidInput)
    throw InputError(where + ": invalid input (a lower limit above its upper one, or a limit "
                             "that is not a number)");
  return {{"x", std::vector<double>(s.x().data(), s.x().data() + s.x().size())},
          {"y", std::vector<double>(s.y().data(), s.y().data() + s.y().size())},
          {"lambda", std::vector<double>(s.lambda().data(), s.lambda().data() + s.lambda().size())},
          {"status", lvi::qp::ToString(info.status)},
          {"iterations", info.iterations},
          {"certified", info.certified},
          {"relative_residual", info.relative_residual},
          {"kkt_residual", info.kkt_residual},
          {"solve_us", info.solve_us}};
}

json ReadJson(const std::string& text, const std::string& where) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(where + ": bad JSON: " + e.what());
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Solve the unified QP  min 1/2 x'Wx + b'x  s.t.  Jx = d, lower <= x <= upper, "
               "a_lower <= Ax <= a_upper  (W positive semidefinite) with the library's solvers; input and output are "
               "JSON.", "lvi_qp"};
  std::string file, batch;
  app.add_option("file", file, "QP as JSON (default: stdin)");
  app.add_option("--batch", batch, "JSON lines: one QP per line, each warm-started from the last");
  std::string method_name = "active_set";
  app.add_option("--method", method_name, "active_set (default), projection or network");
  return lvi::cli::RunMain(app, argc, argv, [&]() -> int {
    lvi::qp::Settings settings;
    const char* method_error = nullptr;
    if (!lvi::qp::ParseMethod(method_name.c_str(), &settings.method, &method_error))
      throw InputError(std::string("--method: ") + method_error + ", got \"" + method_name + "\"");
    if (!batch.empty()) {
      if (!file.empty()) throw InputError("give either FILE or --batch FILE.jsonl, not both");
      std::ifstream in(batch);
      if (!in) throw InputError("cannot open '" + batch + "'");
      std::string line;
      int lineno = 0;
      std::unique_ptr<lvi::qp::Solver> solver;
      std::ostringstream out;  // nothing printed unless every line is good
      while (std::getline(in, line)) {
        ++lineno;
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        const std::string where = batch + ":" + std::to_string(lineno);
        lvi::qp::QpProblem qp;
        try {
          qp = Parse(ReadJson(line, where));
        } catch (const InputError& e) {
          const std::string msg = e.what();
          throw InputError(msg.rfind(where, 0) == 0 ? msg : where + ": " + msg);
        }
        if (!solver || solver->n() != qp.n() || solver->m() != qp.m() || solver->r() != qp.r())
          solver = lvi::qp::MakeSolver(qp.n(), qp.m(), qp.r(), settings);
        solver->Solve(qp);
        out << Result(*solver, where).dump() << "\n";
      }
      if (lineno == 0) throw InputError(batch + ": empty");
      std::cout << out.str();
      return 0;
    }
    std::string text;
    if (file.empty() || file == "-") {
      std::stringstream ss;
      ss << std::cin.rdbuf();
      text = ss.str();
    } else {
      std::ifstream in(file);
      if (!in) throw InputError("cannot open '" + file + "'");
      std::stringstream ss;
      ss << in.rdbuf();
      text = ss.str();
    }
    const std::string where = file.empty() ? "stdin" : file;
    const lvi::qp::QpProblem qp = Parse(ReadJson(text, where));
    const std::unique_ptr<lvi::qp::Solver> solver =
        lvi::qp::MakeSolver(qp.n(), qp.m(), qp.r(), settings);
    solver->Solve(qp);
    std::cout << Result(*solver, where).dump() << "\n";
    return 0;
  });
}
