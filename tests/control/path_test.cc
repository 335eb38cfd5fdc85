// WaypointPath and CirclePath (controller/control/path.h) against analytic properties, with the
// derivative of position by central finite differences as an independent oracle for the
// analytic velocity and acceleration; and the scenario tables that select them.
#include "controller/control/path.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "controller/control/scenario.h"

namespace lvi::control {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;

struct Sample {
  TaskReference p;
  OrientationReference o;
};

template <class PathT>
Sample At(const PathT& path, double t) {
  Sample s;
  path.At(t, s.p, s.o);
  return s;
}

// Central differences of position (and velocity) and of the orientation (Log of the relative
// rotation) against the analytic rates, at every sample of [t0, t1].
template <class PathT>
void ExpectDerivativesMatchFiniteDifferences(const PathT& path, double t0, double t1) {
  const double h = 1e-5;
  double worst_v = 0.0, worst_a = 0.0, worst_w = 0.0, worst_wd = 0.0;
  for (double t = t0 + 2 * h; t < t1 - 2 * h; t += 0.0137) {
    const Sample m = At(path, t - h), c = At(path, t), p = At(path, t + h);
    worst_v = std::max(worst_v, ((p.p.r - m.p.r) / (2 * h) - c.p.rd).norm());
    worst_a = std::max(worst_a, ((p.p.rd - m.p.rd) / (2 * h) - c.p.rdd).norm());
    const Vector3d w_fd = LogSO3(p.o.R * m.o.R.transpose()) / (2 * h);
    worst_w = std::max(worst_w, (w_fd - c.o.w).norm());
    worst_wd = std::max(worst_wd, ((p.o.w - m.o.w) / (2 * h) - c.o.wd).norm());
  }
  // Central differences of a smooth path err by O(h^2 * third derivative) + rounding (1e-16 / h).
  EXPECT_LT(worst_v, 1e-6);
  EXPECT_LT(worst_a, 1e-6);
  EXPECT_LT(worst_w, 1e-6);
  EXPECT_LT(worst_wd, 1e-6);
}

class WaypointPathTest : public ::testing::Test {
 protected:
  const Vector3d start_{0.5, -0.1, 0.6};
  const Matrix3d R0_ = ExpSO3(Vector3d(0.1, -0.2, 0.3));
  WaypointSpec spec_ = [] {
    WaypointSpec w;
    w.points = {Vector3d(0.6, 0.0, 0.6), Vector3d(0.6, 0.1, 0.5), Vector3d(0.5, 0.2, 0.55),
                Vector3d(0.55, 0.2, 0.6)};
    w.times = {1.0, 1.8, 3.0, 3.5};
    w.rotations = {Vector3d(0.1, -0.2, 0.5), Vector3d(0.0, 0.2, 0.5), Vector3d(0.3, 0.0, 0.0),
                   Vector3d(0.3, 0.0, 0.2)};
    return w;
  }();
  WaypointPath dut_{start_, R0_, spec_};
};

TEST_F(WaypointPathTest, PassesThroughEveryPointAtItsTime) {
  const Sample s0 = At(dut_, 0.0);
  EXPECT_LT((s0.p.r - start_).norm(), 1e-15);
  EXPECT_LT((s0.o.R - R0_).norm(), 1e-15);
  for (size_t k = 0; k < spec_.points.size(); ++k) {
    const Sample s = At(dut_, spec_.times[k]);
    EXPECT_LT((s.p.r - spec_.points[k]).norm(), 1e-12) << k;
    EXPECT_LT((s.o.R - ExpSO3(spec_.rotations[k])).norm(), 1e-12) << k;
    // Just before the knot (the other segment's end) too.
    const Sample b = At(dut_, spec_.times[k] - 1e-9);
    EXPECT_LT((b.p.r - spec_.points[k]).norm(), 1e-8) << k;
  }
}

TEST_F(WaypointPathTest, AtRestAtTheStartAndAtTheLastPoint) {
  for (double t : {-1.0, 0.0, 3.5, 4.0, 1e9}) {
    const Sample s = At(dut_, t);
    EXPECT_EQ(s.p.rd.norm(), 0.0) << t;
    EXPECT_EQ(s.p.rdd.norm(), 0.0) << t;
    EXPECT_EQ(s.o.w.norm(), 0.0) << t;
    EXPECT_EQ(s.o.wd.norm(), 0.0) << t;
  }
  // ... and continuously so: just inside the ends, velocity and acceleration are small.
  EXPECT_LT(At(dut_, 1e-6).p.rd.norm(), 1e-9);
  EXPECT_LT(At(dut_, 1e-6).p.rdd.norm(), 1e-4);
  EXPECT_LT(At(dut_, 3.5 - 1e-6).p.rd.norm(), 1e-9);
  EXPECT_LT(At(dut_, 3.5 - 1e-6).p.rdd.norm(), 1e-4);
  const Sample end = At(dut_, 1e9);
  EXPECT_LT((end.p.r - spec_.points.back()).norm(), 1e-15);
}

TEST_F(WaypointPathTest, VelocityAndAccelerationContinuousAtTheJoins) {
  // C^2: the two sides of each inner knot agree to O(eps) (a jump would be O(1)).
  const double e = 1e-8;
  for (size_t k = 0; k + 1 < spec_.times.size(); ++k) {
    const double t = spec_.times[k];
    const Sample l = At(dut_, t - e), r = At(dut_, t + e);
    EXPECT_LT((l.p.rd - r.p.rd).norm(), 1e-6) << k;
    EXPECT_LT((l.p.rdd - r.p.rdd).norm(), 1e-5) << k;
    EXPECT_LT((l.o.w - r.o.w).norm(), 1e-6) << k;
    EXPECT_LT((l.o.wd - r.o.wd).norm(), 1e-5) << k;
  }
}

TEST_F(WaypointPathTest, InnerVelocitiesAreTheWeightedChordSlopesOrZeroWhereTheAxisTurnsBack) {
  // Knot 1 (t = 1): chords (0.1, 0.1, 0) / 1 s and (0, 0.1, -0.1) / 0.8 s.
  const Vector3d v = At(dut_, 1.0).p.rd;
  const double h0 = 1.0, h1 = 0.8;
  EXPECT_NEAR(v.x(), 0.0, 1e-12);  // 0.1 then 0: no common sign
  EXPECT_NEAR(v.y(), (h1 * 0.1 + h0 * 0.125) / (h0 + h1), 1e-12);
  EXPECT_NEAR(v.z(), 0.0, 1e-12);  // 0 then -0.125
  // Knot 3 (t = 3): x turns back (-0.1 then +0.05): zero.
  EXPECT_NEAR(At(dut_, 3.0).p.rd.x(), 0.0, 1e-12);
}

TEST_F(WaypointPathTest, AnalyticRatesMatchFiniteDifferences) {
  ExpectDerivativesMatchFiniteDifferences(dut_, 0.0, 3.5);
}

TEST(QuinticSegment, MeetsAllSixBoundaryValues) {
  const Vector3d p0(0.1, -0.2, 0.3), v0(0.5, 0.0, -0.4), a0(-1.0, 2.0, 0.5);
  const Vector3d p1(0.4, 0.1, 0.0), v1(-0.2, 0.3, 0.1), a1(0.7, -0.3, -2.0);
  const QuinticSegment q = QuinticSegment::Make(3.0, 0.7, p0, v0, a0, p1, v1, a1);
  Vector3d p, v, a;
  q.Eval(0.0, p, v, a);
  EXPECT_LT((p - p0).norm() + (v - v0).norm() + (a - a0).norm(), 1e-12);
  q.Eval(0.7, p, v, a);
  EXPECT_LT((p - p1).norm(), 1e-12);
  EXPECT_LT((v - v1).norm(), 1e-11);
  EXPECT_LT((a - a1).norm(), 1e-10);
}

TEST(WaypointPath, RejectsBadInput) {
  WaypointSpec w;
  EXPECT_THROW(WaypointPath(Vector3d::Zero(), Matrix3d::Identity(), w), std::invalid_argument);
  w.points = {Vector3d(1, 0, 0), Vector3d(2, 0, 0)};
  w.times = {1.0, 1.0};
  EXPECT_THROW(WaypointPath(Vector3d::Zero(), Matrix3d::Identity(), w), std::invalid_argument);
  w.times = {1.0};
  EXPECT_THROW(WaypointPath(Vector3d::Zero(), Matrix3d::Identity(), w), std::invalid_argument);
  w.times = {1.0, 2.0};
  w.points[1].x() = std::nan("");
  EXPECT_THROW(WaypointPath(Vector3d::Zero(), Matrix3d::Identity(), w), std::invalid_argument);
}

class CirclePathTest : public ::testing::Test {
 protected:
  const Vector3d start_{0.4, 0.0, 0.5};
  CircleSpec spec_ = [] {
    CircleSpec c;
    c.center = Vector3d(0.4, 0.1, 0.9);  // projected into z = 0.5: (0.4, 0.1, 0.5), R = 0.1
    c.normal = Vector3d(0.0, 0.0, 2.0);
    c.turns = 2.0;
    c.period = 1.5;
    c.ramp = 1.0;
    return c;
  }();
  CirclePath dut_{start_, Matrix3d::Identity(), spec_};
};

TEST_F(CirclePathTest, RadiusAndPlane) {
  EXPECT_NEAR(dut_.radius(), 0.1, 1e-15);
  EXPECT_LT((dut_.center() - Vector3d(0.4, 0.1, 0.5)).norm(), 1e-15);
  for (double t = 0.0; t <= dut_.end_time() + 0.5; t += 0.01) {
    const Sample s = At(dut_, t);
    EXPECT_NEAR((s.p.r - dut_.center()).norm(), 0.1, 1e-12) << t;
    EXPECT_NEAR(s.p.r.z(), 0.5, 1e-12) << t;
    EXPECT_NEAR(s.p.rd.z(), 0.0, 1e-12) << t;
  }
}

TEST_F(CirclePathTest, PeriodTurnsAndRest) {
  EXPECT_DOUBLE_EQ(dut_.end_time(), 2.0 * 1.5 + 1.0);
  // Cruise: the speed is R 2 pi / period, and one period later the point is the same.
  const double cruise = 0.1 * 2.0 * kPi / 1.5;
  for (double t : {1.0, 1.4, 2.0, 2.9, 3.0}) {
    EXPECT_NEAR(At(dut_, t).p.rd.norm(), cruise, 1e-12) << t;
  }
  EXPECT_LT((At(dut_, 1.1).p.r - At(dut_, 1.1 + 1.5).p.r).norm(), 1e-12);
  // The angle covers 2 pi turns; two whole turns end where they started, at rest.
  double th = 0, thd = 0, thdd = 0;
  dut_.Angle(dut_.end_time(), th, thd, thdd);
  EXPECT_NEAR(th, 4.0 * kPi, 1e-12);
  for (double t : {0.0, dut_.end_time(), dut_.end_time() + 1.0}) {
    const Sample s = At(dut_, t);
    EXPECT_LT((s.p.r - start_).norm(), 1e-12) << t;
    EXPECT_EQ(s.p.rd.norm(), 0.0) << t;
    EXPECT_EQ(s.p.rdd.norm(), 0.0) << t;
  }
  // Counter-clockwise about +z: the start moves towards -x... tangent n x e1 = z x (0,-1,0) = +x.
  EXPECT_GT(At(dut_, 0.5).p.rd.x(), 0.0);
}

TEST_F(CirclePathTest, AccelerationContinuousAtTheRampEnds) {
  const double e = 1e-8;
  for (double t : {1.0, dut_.end_time() - 1.0}) {
    EXPECT_LT((At(dut_, t - e).p.rdd - At(dut_, t + e).p.rdd).norm(), 1e-5) << t;
  }
}

TEST_F(CirclePathTest, AnalyticRatesMatchFiniteDifferences) {
  ExpectDerivativesMatchFiniteDifferences(dut_, 0.0, dut_.end_time());
}

TEST(CirclePath, RejectsBadInput) {
  CircleSpec c;
  c.center = Vector3d(0, 0, 1);  // on the axis through the start
  EXPECT_THROW(CirclePath(Vector3d::Zero(), Matrix3d::Identity(), c), std::invalid_argument);
  c.center = Vector3d(1, 0, 0);
  c.ramp = 2.0;  // > turns * period
  EXPECT_THROW(CirclePath(Vector3d::Zero(), Matrix3d::Identity(), c), std::invalid_argument);
  c.ramp = 0.5;
  c.normal = Vector3d::Zero();
  EXPECT_THROW(CirclePath(Vector3d::Zero(), Matrix3d::Identity(), c), std::invalid_argument);
}

// The scenario tables: exactly one reference table; the keys checked against [task].
std::string Base(const std::string& extra) {
  return "name = \"t\"\nq0 = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]\nduration = 4.0\n" + extra;
}
const char* kWaypoints = "[waypoints]\npoints = [[0.5, 0.0, 0.6], [0.5, 0.1, 0.6]]\ntimes = [1.0, 2.0]\n";
const char* kCircle = "[circle]\ncenter = [0.5, 0.0, 0.6]\nnormal = [0, 0, 1]\nturns = 1\nperiod = 2.0\n";
const char* kLine = "[line]\ndelta = [0.1, 0.0, 0.0]\n";

TEST(PathScenario, EachTableSelectsItsPath) {
  EXPECT_EQ(ParseScenario(Base(kLine)).path, Scenario::Path::kLine);
  const Scenario w = ParseScenario(Base(kWaypoints));
  EXPECT_EQ(w.path, Scenario::Path::kWaypoints);
  ASSERT_EQ(w.waypoints.points.size(), 2u);
  EXPECT_EQ(w.waypoints.points[1], Vector3d(0.5, 0.1, 0.6));
  EXPECT_EQ(w.waypoints.times[1], 2.0);
  const Scenario c = ParseScenario(Base(kCircle));
  EXPECT_EQ(c.path, Scenario::Path::kCircle);
  EXPECT_EQ(c.circle.period, 2.0);
  EXPECT_EQ(c.circle.ramp, 2.0);  // default: min(period, turns * period)
}

void ExpectError(const std::string& text, const std::string& fragment) {
  try {
    ParseScenario(text);
    ADD_FAILURE() << "no error for: " << text;
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(PathScenario, NoneOrTwoTablesAreOneLineErrors) {
  ExpectError(Base(""), "expected one of [line], [waypoints], [circle]");
  ExpectError(Base(std::string(kLine) + kWaypoints), "got both");
  ExpectError(Base(std::string(kCircle) + kWaypoints), "got both");
}

TEST(PathScenario, BadWaypointAndCircleKeys) {
  ExpectError(Base("[waypoints]\npoints = [[0.5, 0.0, 0.6]]\ntimes = [5.0]\n"), "after duration");
  ExpectError(Base("[waypoints]\npoints = [[0.5, 0.0, 0.6], [1, 1, 1]]\ntimes = [2.0, 1.0]\n"),
              "strictly increasing");
  ExpectError(Base("[waypoints]\npoints = [[0.5, 0.0, 0.6]]\ntimes = [1.0, 2.0]\n"), "one time per point");
  ExpectError(Base("[waypoints]\npoints = [[0.5, 0.0]]\ntimes = [1.0]\n"), "waypoints.points[0]");
  ExpectError(Base(std::string("[task]\ntype = \"pose\"\n") + kWaypoints), "waypoints.rotations");
  ExpectError(Base("[waypoints]\npoints = [[0.5, 0.0, 0.6]]\ntimes = [1.0]\nrotations = [[0, 0, 0]]\n"),
              "not allowed for a position task");
  ExpectError(Base(std::string("[task]\nrotation = [0, 0, 1]\n") + kCircle), "task.rotation");
  ExpectError(Base("[circle]\ncenter = [0.5, 0.0, 0.6]\nnormal = [0, 0, 1]\nturns = 2\nperiod = 2.0\n"),
              "longer than duration");
  ExpectError(Base("[circle]\ncenter = [0.5, 0.0, 0.6]\nnormal = [0, 0, 0]\nturns = 1\nperiod = 1.0\n"),
              "circle.normal");
  ExpectError(Base("[circle]\ncenter = [0.5, 0.0, 0.6]\nnormal = [0, 0, 1]\nturns = 1\n"), "circle.period");
}

}  // namespace
}  // namespace lvi::control
