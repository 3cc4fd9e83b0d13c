#pragma once
// The plotting module's inside, shared by its three files: numbers.cpp (ticks, labels,
// titles, escaping), draw.cpp (axes, series, legends, the SVG text) and svg_plot.cpp (the
// two pictures). Not part of the interface (svg_plot.hpp is).
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "convoy/plot/svg_plot.hpp"

namespace convoy::plot::detail {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kFontPx = 13.0;
// Layout only: a generous average advance of a sans-serif character at kFontPx, so that
// estimated label widths err on the wide side and labels keep apart.
inline constexpr double kCharPx = 7.5;
inline constexpr double kTickPx = 5.0;
inline constexpr double kLegendRowPx = 18.0;
inline constexpr double kLegendSamplePx = 22.0;
// Points closer than this to the last point kept are dropped: a 60 s run at 50 Hz is 3000
// points per truck, most of them on the same pixel. The line moves by at most this much.
inline constexpr double kDecimatePx = 0.5;
// Tolerance, in steps, for a tick on the edge of the range (hi / step is rarely an exact
// integer in binary).
inline constexpr double kTickTolerance = 1e-6;

// 10^e exactly for the exponents ticks need.
double pow10i(int e);

struct Step {  // mantissa * 10^exponent, mantissa 1, 2 or 5
  int mantissa = 0;
  int exponent = 0;
  [[nodiscard]] double value() const { return tick(1.0); }
  // k * step, computed so that decimals come out as the doubles nearest them: 3 * 0.1 is
  // 0.30000000000000004, 3 / 10 is 0.3.
  [[nodiscard]] double tick(double k) const {
    const double km = k * mantissa;
    return exponent >= 0 ? km * pow10i(exponent) : km / pow10i(-exponent);
  }
  [[nodiscard]] double first(double lo) const { return std::ceil(lo / value() - kTickTolerance); }
  [[nodiscard]] double last(double hi) const { return std::floor(hi / value() + kTickTolerance); }
  [[nodiscard]] double count(double lo, double hi) const { return last(hi) - first(lo) + 1.0; }
};

Step find_step(double lo, double hi, int max_ticks);
std::vector<double> ticks_of(const Step& s, double lo, double hi);
std::string fixed(double v, int decimals);
std::string general(double v, int digits);

// A pixel coordinate, to a tenth of a pixel. Clamped far outside any picture: a value a
// thousand ranges off the axis still draws (clipped) without a coordinate in the millions.
std::string px(double v);
std::string quoted(std::string_view text);
double text_width(std::string_view s);

// Maps data to pixels inside the plot area [left, left + width] x [top, top + height], y up.
struct Frame {
  double left = 0.0, top = 0.0, width = 1.0, height = 1.0;
  double x0 = 0.0, x1 = 1.0, y0 = 0.0, y1 = 1.0;
  [[nodiscard]] double X(double x) const { return left + (x - x0) / (x1 - x0) * width; }
  [[nodiscard]] double Y(double y) const { return top + height - (y - y0) / (y1 - y0) * height; }
};

struct Range {
  double lo = kInf, hi = -kInf;  // empty
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  [[nodiscard]] bool empty() const { return !(hi >= lo); }
};

struct Resolved {
  double lo = 0.0, hi = 1.0;
  bool fixed_lo = false, fixed_hi = false;
};

struct Ticks {
  std::vector<double> at;
  std::vector<std::string> labels;
  [[nodiscard]] double widest() const {
    double w = 0.0;
    for (const auto& l : labels) w = std::max(w, text_width(l));
    return w;
  }
};

struct LegendEntry {
  std::string label, colour;
  double width = 1.5;
  bool dashed = false;
  bool swatch = false;  // a filled square (a zone) instead of a line
  double opacity = 1.0;
  bool always = false;  // kept when the legend is too long (a reference line among many trucks)
};

class Svg {
 public:
  Svg(double width, double height) {
    os_ << "<svg xmlns='http://www.w3.org/2000/svg' width='" << px(width) << "' height='" << px(height)
        << "' viewBox='0 0 " << px(width) << ' ' << px(height) << "' font-family='sans-serif' font-size='"
        << px(kFontPx) << "'>\n<rect width='100%' height='100%' fill='white'/>\n";
  }
  std::ostringstream& os() { return os_; }
  void text(double x, double y, std::string_view s, const char* anchor = "start", std::string_view extra = "") {
    os_ << "<text x='" << px(x) << "' y='" << px(y) << "'";
    if (std::string_view(anchor) != "start") os_ << " text-anchor='" << anchor << "'";
    if (!extra.empty()) os_ << ' ' << extra;
    os_ << '>' << xml_escape(s) << "</text>\n";
  }
  void line(double x1, double y1, double x2, double y2, std::string_view colour, double width,
            bool dashed = false) {
    os_ << "<line x1='" << px(x1) << "' y1='" << px(y1) << "' x2='" << px(x2) << "' y2='" << px(y2)
        << "' stroke=" << quoted(colour) << " stroke-width='" << px(width) << "'";
    if (dashed) os_ << " stroke-dasharray='6,4'";
    os_ << "/>\n";
  }
  std::string finish() {
    os_ << "</svg>\n";
    return os_.str();
  }

 private:
  std::ostringstream os_;
};

// The axis' own bounds where it has them, the data's elsewhere, never empty or a point.
Resolved resolve(const Axis& a, const Range& data);
// The unfixed ends out to whole steps, so the axis ends on a tick. Widening can make the
// range take a larger step (0..0.34 goes to 0..0.35 in 0.05 steps, which is one tick too
// many, so 0.1 steps): then again with that step, until the step stays.
void widen_to_ticks(Resolved& r, int max_ticks);
Ticks numeric_ticks(const Step& s, double lo, double hi);
// A numeric x axis across width_px: as many ticks as fit with their labels apart (at most
// 8), the range widened to them where the axis leaves it free. Returns the range and ticks.
std::pair<Resolved, Ticks> horizontal_axis(const Axis& a, const Range& data, double width_px);
// A y axis of plot_h pixels: at most one tick per 22 px (labels are 13 px high), at most 8.
int vertical_ticks(double plot_h);
std::pair<Resolved, Ticks> vertical_axis(const Axis& a, Range data, double plot_h,
                                         const std::vector<std::pair<double, std::string>>& categories);
double legend_width(const std::vector<LegendEntry>& entries, double total_width);
// One clip path per plot area; ids are unique within the document.
void begin_clip(Svg& svg, const Frame& f, int id);
void end_clip(Svg& svg);
// The frame, grid lines, tick marks and labels, and the axis titles of one plot area.
void draw_axes(Svg& svg, const Frame& f, const Ticks& xt, const Ticks& yt, const Axis& xa, const Axis& ya);
// Keeps the first and last point of a run and any point at least kDecimatePx from the
// last one kept.
std::vector<std::pair<double, double>> decimate(const std::vector<std::pair<double, double>>& run);
void emit_run(Svg& svg, const std::vector<std::pair<double, double>>& run, const Series& s);
void draw_series(Svg& svg, const Frame& f, const Series& s, bool step);
void draw_entry(Svg& svg, const LegendEntry& e, double x0, double y);
void draw_legend(Svg& svg, const std::vector<LegendEntry>& entries, double x0, double top, double height);

}  // namespace convoy::plot::detail
