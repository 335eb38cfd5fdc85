// lvi_pc_bench: iterations and time of the inversion-free projection method (qp::PcSolver) on
// generated QPs with a known solution (tests/qp/qp_test_util.h MakeKnownQp), cold start, for
// both variants (He's also with Anderson acceleration) and four condition numbers of W; the
// default solver (LviSolver) timed on the same QPs in the same run. Prints a Markdown table. docs/SOLVER.md quotes it.
//   lvi_pc_bench [--qps N] [--cap ITERATIONS] [--seed S]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "qp/lvi_solver.h"
#include "qp/pc_solver.h"
#include "tests/qp/qp_test_util.h"

namespace {

double Pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(p / 100.0 * v.size()));
  return v[k];
}

}  // namespace

int main(int argc, char** argv) {
  int qps = 200, cap = 100000;
  unsigned seed = 7;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "lvi_pc_bench: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--qps") qps = std::atoi(next());
    else if (a == "--cap") cap = std::atoi(next());
    else if (a == "--seed") seed = static_cast<unsigned>(std::atoi(next()));
    else {
      std::fprintf(stderr, "lvi_pc_bench: unknown option %s (--qps N, --cap N, --seed S)\n", a.c_str());
      return 2;
    }
  }
  if (qps < 1 || cap < 1) {
    std::fprintf(stderr, "lvi_pc_bench: --qps and --cap must be >= 1\n");
    return 2;
  }
  using lvi::qp::PcSettings;
  using lvi::qp::PcSolver;
  using lvi::qp::Status;
  using lvi::qp::PcVariant;
  using clk = std::chrono::steady_clock;
  std::printf("n = 6, m = 3, one lower and one upper bound active, %d QPs per row, cold start, cap %d\n\n",
              qps, cap);
  std::printf("| cond(W) | variant | solved | iterations median / p90 / max | us per solve median | ns per iteration median | default solver us median | ratio |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  struct Config {
    PcVariant v;
    int anderson;  // PcSettings::anderson_memory (0 = the plain step)
  };
  const PcSettings defaults;
  for (double cond : {10.0, 1e2, 1e3, 1e5}) {
    for (const Config c : {Config{PcVariant::k94Lvi, 0}, Config{PcVariant::kHeAdaptive, 0},
                           Config{PcVariant::kHeAdaptive, defaults.anderson_memory}}) {
      const PcVariant v = c.v;
      std::mt19937 rng(seed);
      std::vector<double> its, us, nspi, ref_us;
      int solved = 0;
      for (int t = 0; t < qps; ++t) {
        const auto k = lvi::qp::testing::MakeKnownQp(rng, 6, 3, cond, 1, 1, 0);
        PcSettings s;
        s.variant = v;
        s.anderson_memory = c.anderson;
        s.max_iterations = cap;
        s.warm_start = false;
        PcSolver pc(6, 3, s);
        lvi::qp::LviSolver ref(6, 3);
        const auto t0 = clk::now();
        const auto& info = pc.Solve(k.qp);
        const double u = std::chrono::duration<double, std::micro>(clk::now() - t0).count();
        ref.Solve(k.qp);
        ref_us.push_back(ref.info().solve_us);
        if (info.status != Status::kSolved) continue;
        ++solved;
        its.push_back(info.iterations);
        us.push_back(u);
        if (info.iterations > 0) nspi.push_back(1e3 * u / info.iterations);
      }
      const double ref_med = Pct(ref_us, 50);
      std::printf("| %g | %s%s | %d/%d | %.0f / %.0f / %.0f | %.1f | %.0f | %.2f | %.0f |\n", cond,
                  lvi::qp::ToString(v), c.anderson > 0 ? " + anderson" : "", solved, qps, Pct(its, 50), Pct(its, 90),
                  its.empty() ? 0.0 : *std::max_element(its.begin(), its.end()), Pct(us, 50),
                  Pct(nspi, 50), ref_med, ref_med > 0 ? Pct(us, 50) / ref_med : 0.0);
    }
  }
  return 0;
}
