#pragma once
// Plots as SVG text: stacked panels of series over x (gaps, speeds, run modes, solve times
// over time) and equal-aspect maps in metres (walls, columns, ground zones, paths). Axes
// carry 1-2-5 ticks with labels and "name [unit]"; each picture has a legend. Plain C++
// and std only: convoy-sim draws its pictures with it, and convoy-log draws the same ones
// from field logs without linking the simulator.
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace convoy::plot {

// One line. x[k] and y[k] are a point (the shorter vector decides how many). A point with
// a non-finite coordinate is not drawn and breaks the line there: the parts either side
// are separate polylines. Lines are clipped to the plot area.
struct Series {
  std::string label;             // the legend entry; empty: not in the legend
  std::string colour = "black";  // any SVG colour
  std::vector<double> x, y;
  double width = 1.5;  // [px]
  bool dashed = false;
  // Hold each value until the next x (run modes, counters) instead of joining the points
  // by straight lines. A non-finite y still holds the value before it up to its x.
  bool step = false;
};

struct Axis {
  std::string label;  // "t"
  std::string unit;   // "s": the axis reads "t [s]"; empty: "t"
  // Unset: the finite data's range, widened to whole tick steps (on a map: 5 % more, see
  // MapFigure). A max not above min is ignored (taken from the data).
  std::optional<double> min, max;
};

// A horizontal reference line across a panel, dashed: a set point, a limit.
struct HLine {
  double y = 0.0;
  std::string label;  // the legend entry; empty: not in the legend
  std::string colour = "black";
};

struct Panel {
  std::string title;
  Axis x, y;
  std::vector<Series> series;
  // Named y ticks instead of numbers, for mode plots: {{0, "INIT"}, {2, "CONVOY"}}. The y
  // range then covers every category and value with 0.5 to spare (half of a mode's 1).
  std::vector<std::pair<double, std::string>> y_categories;
  std::vector<HLine> hlines;
  double height_px = 240.0;  // the whole panel: title, plot area and x axis
};

// What a map draws, in this order (later over earlier), all in data units (metres).
struct Rect {  // a ground zone
  double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;
  std::string fill = "#d9d9d9";
  std::string title;  // shown on hover, and once per distinct title in the legend
  double opacity = 0.7;
};
struct Segment {  // a wall
  double x0 = 0.0, y0 = 0.0, x1 = 0.0, y1 = 0.0;
  std::string colour = "black";
  double width = 3.0;  // [px]
};
struct Disc {  // a column; r in data units, so it keeps its size on the map
  double x = 0.0, y = 0.0, r = 0.0;
  std::string fill = "#555";
};
struct Marker {  // a point of interest (where a truck ended), a fixed size in pixels
  double x = 0.0, y = 0.0;
  std::string colour = "black";
  double radius_px = 4.0;
};

// An x-y plot where a metre is as long on both axes. The range is everything drawn plus
// 5 % each side, unless the axes fix it; equal scale wins over a fixed range, which is
// widened on one axis to keep it.
struct MapFigure {
  std::string title;
  Axis x{"x", "m", std::nullopt, std::nullopt};
  Axis y{"y", "m", std::nullopt, std::nullopt};
  std::vector<Rect> rects;
  std::vector<Segment> segments;
  std::vector<Disc> discs;
  std::vector<Series> paths;  // Series::step is ignored here
  std::vector<Marker> markers;
  double width_px = 1000.0;
};

// Panels stacked top to bottom in one SVG document; each has its own axes and legend, and
// the plot areas are aligned (one left margin for all). No panel or an empty panel renders
// a valid picture (an empty axis spans 0..1).
[[nodiscard]] std::string render_panels(const std::vector<Panel>& panels, double width_px = 1000.0);
[[nodiscard]] std::string render_map(const MapFigure& map);

// Writes svg to path; throws std::runtime_error naming the file when it cannot.
void write_file(const std::string& path, const std::string& svg);

// The pieces, public for titles and for the tests.

// Ticks in [lo, hi]: the multiples of the smallest step of 1, 2 or 5 times a power of ten
// that gives at most max_ticks (at least 2) of them. The values are exact decimals (0.3 is
// the double nearest 0.3, not 3 * 0.1). Empty when lo or hi is not finite or hi < lo.
[[nodiscard]] std::vector<double> nice_ticks(double lo, double hi, int max_ticks = 8);
// The step nice_ticks uses for the same arguments (0 where it returns nothing).
[[nodiscard]] double nice_step(double lo, double hi, int max_ticks = 8);
// A tick value with as many decimals as its step needs: 0.1, never 0.1000000001 or -0.
[[nodiscard]] std::string tick_label(double value, double step);
// value to `significant` digits for a title, trailing zeros dropped, no exponent for
// ordinary magnitudes: 2.61369 -> "2.61", 6 -> "6", 1234.5 -> "1230". Not finite: "n/a".
[[nodiscard]] std::string round_for_title(double value, int significant = 3);
// Truck i's colour (0-based), the same in every picture of convoy-sim and convoy-log.
[[nodiscard]] const char* truck_colour(std::size_t truck);
// "t [s]", or "t" without a unit.
[[nodiscard]] std::string axis_title(const Axis& a);
// text with & < > ' " as entities and control characters (invalid in XML) dropped.
[[nodiscard]] std::string xml_escape(std::string_view text);

}  // namespace convoy::plot
