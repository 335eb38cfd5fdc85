#pragma once
// Generators of hard QPs (n <= 10, m <= 6) for the solver tests and the worst-case benchmark
// (lvi_qp_bench --generate). Each class is built so that what the answer must be is known by
// construction: feasible or infeasible, and for kDegenerate the exact minimiser.
//
//   random           random J, d = J x0 with x0 inside the box (feasible)
//   rank_deficient   J = A B with rank r < m (or repeated rows), d = J x0 (feasible)
//   ill_conditioned  J = U diag(s) V', cond(J) = 10^U(4, 8), d = J x0 (feasible)
//   degenerate       known minimiser x* with k > n - m bounds active (the active constraints
//                    are linearly dependent), some multipliers zero (feasible, x* known)
//   edge_of_reach    d on (or within 1e-12..1e-3 of) the boundary of the reachable set
//                    {J x : x in box}: feasible set a vertex or a sliver (feasible)
//   infeasible       d beyond that boundary by 1e-6..1 relative (infeasible)
//   inverted         one or two inverted boxes (lo > hi), the rest feasible with those
//                    variables at their midpoints (status kInfeasible by contract)
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "qp/qp_problem.h"

namespace lvi::qp::testing {

enum class HardClass {
  kRandom,
  kRankDeficient,
  kIllConditioned,
  kDegenerate,
  kEdgeOfReach,
  kInfeasible,
  kInverted,
};

inline const std::vector<HardClass>& AllHardClasses() {
  static const std::vector<HardClass> all = {
      HardClass::kRandom,     HardClass::kRankDeficient, HardClass::kIllConditioned,
      HardClass::kDegenerate, HardClass::kEdgeOfReach,   HardClass::kInfeasible,
      HardClass::kInverted};
  return all;
}

const char* ToString(HardClass c);

struct GeneratedQp {
  QpProblem qp;
  bool feasible = true;        // by construction (for kInverted: once the inverted are fixed)
  bool has_x = false;          // the exact minimiser is known (kDegenerate)
  Eigen::VectorXd x;           // that minimiser
  double cond_j = 1.0;         // cond(J) it was built with (1 if not controlled)
  int rank_j = 0;              // rank(J) by construction
  std::vector<int> inverted;   // kInverted: the inverted variables
  bool bounded = true;         // the objective is bounded below on the feasible set
};

namespace gen_detail {

Eigen::MatrixXd RandomOrthogonal(std::mt19937& rng, int k);

// SPD W with cond 10^U(0, 3), rotated and with a diagonal spread, entries <= 1.
Eigen::MatrixXd RandomW(std::mt19937& rng, int n);

// J (m x n) with singular values log-spaced from 1 to 1/cond (rank min(m, n)).
Eigen::MatrixXd JWithCond(std::mt19937& rng, int m, int n, double cond);

}  // namespace gen_detail

// One QP of class c. n in [2, 10], m in [1, min(6, n - 1)] unless given (>= 0).
GeneratedQp GenerateHardQp(HardClass c, std::mt19937& rng, int n = -1, int m = -1);

// Classes of issue 20 (semidefinite W, absent limits at +-1e20, rows), each with what the
// answer must be known by construction (feasible or not, bounded below or not):
//   semidefinite      W = B B' of rank < n, finite box (a minimiser exists), a few rows
//   null_space_pd     W positive definite on null(J) only (W = N N', N a basis of null(J)),
//                     no box at all (+-1e20): the minimiser exists and is unique (HS53-like)
//   one_sided_rows    rows a- <= A x with a+ = 1e20 (some at +inf), some active; SPD W
//   half_absent_box   half of the box bounds at +-1e20, SPD W, rows two-sided
//   duplicate_rows    rows repeated (same and scaled), zero rows that hold, rank-deficient J
//   infeasible_rows   a row no point of J x = d and the box can meet (infeasible)
//   unbounded         W semidefinite, a direction v with W v = 0, J v = 0, no limit along it,
//                     b'v < 0 (bounded = false), its "bounds" at +-1e20
enum class RowClass {
  kSemidefinite,
  kNullSpacePd,
  kOneSidedRows,
  kHalfAbsentBox,
  kDuplicateRows,
  kInfeasibleRows,
  kUnbounded,
};

inline const std::vector<RowClass>& AllRowClasses() {
  static const std::vector<RowClass> all = {
      RowClass::kSemidefinite,  RowClass::kNullSpacePd,    RowClass::kOneSidedRows,
      RowClass::kHalfAbsentBox, RowClass::kDuplicateRows,  RowClass::kInfeasibleRows,
      RowClass::kUnbounded};
  return all;
}

const char* ToString(RowClass c);

// One QP of class c; n in [3, 8], m in [1, n - 2], r in [1, 4] rows unless the class fixes them.
GeneratedQp GenerateRowClassQp(RowClass c, std::mt19937& rng);

}  // namespace lvi::qp::testing
