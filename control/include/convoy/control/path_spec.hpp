#pragma once
// A path described by a few numbers (a line, a sine, a figure eight, or waypoints through
// a spline), and the one function that builds it: scenario files and the station's
// missions both go through it. Like the rest of control/, nothing here allocates: the
// waypoints live in fixed storage, so the comms task builds a station's mission without
// touching the heap. build_path() is still no real-time call (it may take milliseconds).
#include <array>
#include <cstddef>
#include <span>

#include "convoy/control/path.hpp"

namespace convoy::control {

// The most waypoints a path may have: the station's limit too (one LeaderCommand).
inline constexpr std::size_t kMaxWaypoints = 512;

class Waypoints {
 public:
  // False, and nothing added, once kMaxWaypoints are there.
  [[nodiscard]] bool push(const Vec2& p) {
    if (n_ == kMaxWaypoints) return false;
    p_[n_++] = p;
    return true;
  }
  void clear() { n_ = 0; }
  [[nodiscard]] std::size_t size() const { return n_; }
  [[nodiscard]] std::span<const Vec2> view() const { return {p_.data(), n_}; }

 private:
  std::array<Vec2, kMaxWaypoints> p_{};
  std::size_t n_ = 0;
};

struct PathSpec {
  enum class Kind { kLine, kSine, kFigureEight, kWaypoints };
  Kind kind = Kind::kLine;
  double length = 100.0;      // line, sine [m]
  double heading = 0.0;       // line, sine: direction [rad]
  double amplitude = 0.0;     // sine [m]
  double wavelength = 50.0;   // sine [m]
  double radius = 20.0;       // figure eight [m]
  int loops = 1;              // figure eight, closed waypoints: repetitions
  bool closed = false;        // waypoints: join the last to the first
  Waypoints waypoints;        // waypoints: at most kMaxWaypoints
  Vec2 origin{0, 0}; // line, sine, figure eight: start point
};

// Points of a built path are this far apart [m].
inline constexpr double kPathSpacing = 0.25;
// Consecutive waypoints closer than this are refused: the spline would turn on the spot [m].
inline constexpr double kMinWaypointSpacing = 0.1;
// A path shorter than this is refused (a truck is 0.57 m long) [m].
inline constexpr double kMinPathLength = 1.0;

// Whether a spec describes a path a truck can drive, checked before anything is built
// (cheap: no sampling). A path is built whole or not at all: it must fit Path::kCapacity
// points at kPathSpacing (about 1 km), since a path that does not fit would silently lose
// its beginning (Path::append drops the oldest points when full).
struct PathCheck {
  enum class Problem {
    kNone,
    kTooFewWaypoints,   // fewer than 2
    kWaypointsTooClose, // waypoints `index` and `next` (0-based) are `value` m apart
    kTooShort,          // `value` m long in all
    kTooLong,           // it needs `points` points (`value` m) > Path::kCapacity
  };
  Problem problem = Problem::kNone;
  std::size_t index = 0, next = 0;
  double value = 0.0;
  std::size_t points = 0;  // the points the path needs (saturates at a large number)
  [[nodiscard]] bool ok() const { return problem == Problem::kNone; }
};
[[nodiscard]] PathCheck check_path(const PathSpec& spec);

// Fills `path` with the path `spec` describes, kPathSpacing between points. When
// check_path finds a problem, `path` is left empty and the check says why.
PathCheck build_path(const PathSpec& spec, Path& path);

}  // namespace convoy::control
