// Arc-length polyline: projection, interpolation, heading, curvature, moving along it.
#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "convoy/control/path.hpp"
#include "convoy/control/path_spec.hpp"

using namespace convoy::control;

namespace {

// Counter-clockwise circle of radius r around the origin, starting at (r, 0).
std::unique_ptr<Path> circle(double r, double arc, double spacing) {
  auto p = std::make_unique<Path>();
  const int n = static_cast<int>(arc / spacing);
  for (int i = 0; i <= n; ++i) {
    const double a = i * spacing / r;
    EXPECT_EQ(p->append({r * std::cos(a), r * std::sin(a)}), AppendResult::kAppended);
  }
  return p;
}

}  // namespace

TEST(Path, StraightLineProjectionAndLateralSign) {
  Path p;
  ASSERT_EQ(p.append({0, 0}), AppendResult::kAppended);
  ASSERT_EQ(p.append({10, 0}), AppendResult::kAppended);
  ASSERT_EQ(p.append({20, 0}), AppendResult::kAppended);
  EXPECT_DOUBLE_EQ(p.length(), 20.0);
  const PathProjection left = p.project({12.5, 3.0});
  ASSERT_TRUE(left.valid);
  EXPECT_NEAR(left.s, 12.5, 1e-12);
  EXPECT_NEAR(left.lateral, 3.0, 1e-12);
  EXPECT_NEAR(p.project({4.0, -2.0}).lateral, -2.0, 1e-12);
  // Past the ends the path extends straight.
  EXPECT_NEAR(p.project({-5.0, 1.0}).s, -5.0, 1e-12);
  EXPECT_NEAR(p.project({26.0, 0.0}).s, 26.0, 1e-12);
  EXPECT_NEAR(p.point_at(-3.0).x(), -3.0, 1e-12);
  EXPECT_NEAR(p.point_at(23.0).x(), 23.0, 1e-12);
}

TEST(Path, CircleHeadingAndCurvature) {
  const double r = 20.0;
  auto p = circle(r, 100.0, 0.25);
  for (double s = 1.0; s < 99.0; s += 3.7) {
    const Vec2 q = p->point_at(s);
    EXPECT_NEAR(q.norm(), r, 2e-3) << s;  // chord sag of 0.25 m segments
    const double a = s / r;
    EXPECT_NEAR(wrap_angle(p->heading_at(s) - (a + std::numbers::pi / 2)), 0.0, 2e-3) << s;
    EXPECT_NEAR(p->curvature_at(s), 1.0 / r, 1e-3) << s;
  }
  // A point outside the circle projects radially, lateral negative (right of a CCW path).
  const PathProjection pr = p->project({25.0 * std::cos(1.0), 25.0 * std::sin(1.0)});
  EXPECT_NEAR(pr.s, 20.0, 1e-2);
  EXPECT_NEAR(pr.lateral, -5.0, 1e-2);
}

TEST(Path, MoveAlongFollowsTheArcNotTheChord) {
  const double r = 20.0;
  auto p = circle(r, 120.0, 0.1);
  const Vec2 start = p->point_at(30.0);
  const double s_back = p->move_along(start, -12.0, 30.0, 15.0);
  const double s_fwd = p->move_along(start, +12.0, 30.0, 15.0);
  EXPECT_NEAR(s_back, 18.0, 1e-9);
  EXPECT_NEAR(s_fwd, 42.0, 1e-9);
  // The chord between the moved points is shorter than the arc: 2 r sin(arc / 2r).
  const double chord = (p->point_at(s_fwd) - start).norm();
  EXPECT_NEAR(chord, 2 * r * std::sin(12.0 / (2 * r)), 1e-3);
}

TEST(Path, WindowedProjectionStaysOnItsBranchAtACrossing) {
  // Figure eight: two circles touching at the origin, so the path passes it twice.
  auto p = std::make_unique<Path>();
  const double r = 10.0;
  const int n = 400;
  for (int i = 0; i < n; ++i) {
    const double a = std::numbers::pi - 2 * std::numbers::pi * i / n;
    ASSERT_NE(p->append({r + r * std::cos(a), r * std::sin(a)}), AppendResult::kRejectedNonFinite);
  }
  for (int i = 0; i <= n; ++i) {
    const double a = 2 * std::numbers::pi * i / n;
    ASSERT_NE(p->append({-r + r * std::cos(a), r * std::sin(a)}), AppendResult::kRejectedNonFinite);
  }
  const double loop = 2 * std::numbers::pi * r;
  const Vec2 near_origin(0.0, 0.05);
  EXPECT_NEAR(p->project(near_origin, 0.3, 3.0).s, 0.0, 0.2);
  EXPECT_NEAR(p->project(near_origin, loop - 0.3, 3.0).s, loop, 0.2);
}

TEST(Path, WithoutAHintAPointWhereTheCourseMeetsItselfIsTakenOnItsEarliestStretch) {
  // Two laps of a circle (closed, one tangent at the seam), started at (r, 0): the start,
  // the second lap's start and the end all pass through there.
  const double r = 10.0, lap = 2 * std::numbers::pi * r;
  auto p = std::make_unique<Path>();
  const int n = 800;
  for (int i = 0; i <= n; ++i) {
    const double a = 4 * std::numbers::pi * i / n;
    ASSERT_EQ(p->append({r * std::cos(a), r * std::sin(a)}), AppendResult::kAppended);
  }
  ASSERT_NEAR(p->length(), 2 * lap, 0.05);
  // At the start, and a little before it, beside it or just past it (odometry noise):
  // the first lap's start, never the end's extension or the second lap.
  for (const Vec2& q : {Vec2(r, 0.0), Vec2(r, -0.01), Vec2(r + 0.02, 0.0), Vec2(r - 0.01, 0.003), Vec2(r, 0.01)}) {
    const PathProjection pr = p->project(q);
    ASSERT_TRUE(pr.valid);
    EXPECT_LT(std::abs(pr.s), 0.05) << q.transpose();
  }
  // A stretch nearer by more than the seam's tolerance is taken: past the end along its
  // tangent, the end's extension; well inside the second lap, the second lap when hinted.
  EXPECT_NEAR(p->project(Vec2(r, 0.5)).s, 0.5, 0.01);  // on the first lap
  const PathProjection past_end = p->project(Vec2(r, -0.5), 2 * lap, 1.0);
  EXPECT_NEAR(past_end.s, 2 * lap - 0.5, 0.01);  // hinted: the end's stretch
  // Adjacent segments are one stretch: the nearest point wins there as before.
  EXPECT_NEAR(p->project(Vec2(r * std::cos(0.3), r * std::sin(0.3))).s, 0.3 * r, 1e-3);
  // A lap shorter than the window: both laps are in it, the hint's is taken.
  const double small = 1.0, small_lap = 2 * std::numbers::pi * small;
  auto c = std::make_unique<Path>();
  for (int i = 0; i <= 400; ++i) {
    const double a = 4 * std::numbers::pi * i / 400;
    ASSERT_EQ(c->append({small * std::cos(a), small * std::sin(a)}), AppendResult::kAppended);
  }
  const Vec2 on(small * std::cos(1.0), small * std::sin(1.0));
  EXPECT_NEAR(c->project(on, small_lap + 1.0, 15.0).s, small_lap + 1.0, 0.01);
  EXPECT_NEAR(c->project(on, 1.0, 15.0).s, 1.0, 0.01);
  EXPECT_NEAR(c->project(on).s, 1.0, 0.01);  // no hint: the earlier lap
}

TEST(Path, RejectsBadPointsAndKeepsArcLengthWhenFull) {
  Path p;
  EXPECT_EQ(p.append({NAN, 0}), AppendResult::kRejectedNonFinite);
  EXPECT_EQ(p.append({0, INFINITY}), AppendResult::kRejectedNonFinite);
  ASSERT_EQ(p.append({0, 0}), AppendResult::kAppended);
  EXPECT_EQ(p.append({0, 0}), AppendResult::kRejectedTooClose);
  EXPECT_EQ(p.size(), 1u);
  EXPECT_FALSE(p.project({1, 1}).valid);

  for (std::size_t i = 1; i < Path::kCapacity; ++i) {
    ASSERT_EQ(p.append({static_cast<double>(i), 0}), AppendResult::kAppended);
  }
  EXPECT_EQ(p.append({static_cast<double>(Path::kCapacity), 0}), AppendResult::kAppendedDroppedOldest);
  EXPECT_EQ(p.size(), Path::kCapacity - Path::kCapacity / 4 + 1);
  EXPECT_DOUBLE_EQ(p.s_begin(), static_cast<double>(Path::kCapacity / 4));
  EXPECT_DOUBLE_EQ(p.s_end(), static_cast<double>(Path::kCapacity));
  // A place keeps its arc length after the oldest points are gone.
  EXPECT_NEAR(p.project({3000.5, 0.0}).s, 3000.5, 1e-9);
}

// check_path counts the points build_path will make without making them, so a path that
// does not fit is refused before anything is built; one that fits is built whole.
TEST(PathSpec, CheckCountsThePointsTheBuildMakesAndAPathTooLongIsNotBuilt) {
  using convoy::control::PathSpec;
  std::vector<PathSpec> specs(5);
  specs[0].kind = PathSpec::Kind::kLine;
  specs[0].length = 321.3;
  specs[1].kind = PathSpec::Kind::kSine;
  specs[1].length = 700;
  specs[1].amplitude = 4;
  specs[2].kind = PathSpec::Kind::kFigureEight;
  specs[2].radius = 15;
  specs[2].loops = 3;
  for (int k = 3; k < 5; ++k) {
    specs[k].kind = PathSpec::Kind::kWaypoints;
    specs[k].closed = k == 4;
    specs[k].loops = 2;
    for (const auto& p : {convoy::control::Vec2(0, 0), {40, 3}, {55, 30}, {20.5, 41}, {-3, 12}}) {
      ASSERT_TRUE(specs[k].waypoints.push(p));
    }
  }
  auto path = std::make_unique<convoy::control::Path>();
  for (const auto& s : specs) {
    const auto check = convoy::control::build_path(s, *path);
    ASSERT_TRUE(check.ok()) << static_cast<int>(s.kind);
    EXPECT_EQ(check.points, path->size()) << static_cast<int>(s.kind);
  }
  PathSpec too_long = specs[2];
  too_long.loops = 5;  // 5 x 2 x 377 points + 1: still fits
  EXPECT_TRUE(convoy::control::build_path(too_long, *path).ok());
  EXPECT_EQ(path->size(), 3771u);
  too_long.loops = 6;  // 4525 points
  const auto check = convoy::control::build_path(too_long, *path);
  EXPECT_EQ(check.problem, convoy::control::PathCheck::Problem::kTooLong);
  EXPECT_EQ(check.points, 4525u);
  EXPECT_EQ(path->size(), 0u) << "a refused path must not be half built";
}
