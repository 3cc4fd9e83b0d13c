#include "convoy/plot/svg_plot.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace convoy::plot {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kFontPx = 13.0;
// Layout only: a generous average advance of a sans-serif character at kFontPx, so that
// estimated label widths err on the wide side and labels keep apart.
constexpr double kCharPx = 7.5;
constexpr double kTickPx = 5.0;
constexpr double kLegendRowPx = 18.0;
constexpr double kLegendSamplePx = 22.0;
// Points closer than this to the last point kept are dropped: a 60 s run at 50 Hz is 3000
// points per truck, most of them on the same pixel. The line moves by at most this much.
constexpr double kDecimatePx = 0.5;
// Tolerance, in steps, for a tick on the edge of the range (hi / step is rarely an exact
// integer in binary).
constexpr double kTickTolerance = 1e-6;

double pow10i(int e) {
  // Exact for |e| <= 22 (10^22 is the largest power of ten a double holds exactly).
  if (e < 0 || e > 22) return std::pow(10.0, e);
  double p = 1.0;
  for (int i = 0; i < e; ++i) p *= 10.0;
  return p;
}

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

Step find_step(double lo, double hi, int max_ticks) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || hi < lo || !std::isfinite(hi - lo)) return {};
  const int n = std::max(2, max_ticks);
  const double span = hi - lo;
  // One value, or a span below the doubles' resolution there: a step of its own magnitude.
  if (span <= 1e-12 * std::max(std::abs(lo), std::abs(hi))) {
    const int e = lo == 0.0 ? 0 : static_cast<int>(std::floor(std::log10(std::abs(lo))));
    return {1, std::clamp(e, -300, 300)};
  }
  // The step is at least span / n; start one decade below that and take the first that fits.
  const int e0 = std::clamp(static_cast<int>(std::floor(std::log10(span / n))) - 1, -320, 300);
  for (int e = e0; e <= e0 + 3; ++e) {
    for (const int m : {1, 2, 5}) {
      const Step s{m, e};
      if (s.value() > 0.0 && std::isfinite(s.value()) && s.count(lo, hi) <= n) return s;
    }
  }
  return {};
}

std::vector<double> ticks_of(const Step& s, double lo, double hi) {
  std::vector<double> out;
  if (s.mantissa == 0) return out;
  const double k0 = s.first(lo), k1 = s.last(hi);
  // Bounded: find_step allows at most a handful; a step passed in for a map axis (the
  // other axis' step) at most a few dozen.
  for (double k = k0; k <= k1 && out.size() < 200 && k + 1.0 != k; k += 1.0) out.push_back(s.tick(k));
  return out;
}

std::string fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", std::clamp(decimals, 0, 20), v);
  std::string s = buf;
  // "-0", "-0.00": a negative value that rounds to zero prints as zero.
  if (s.size() > 1 && s[0] == '-' && s.find_first_not_of("0.", 1) == std::string::npos) s.erase(0, 1);
  return s;
}

std::string general(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", std::clamp(digits, 1, 17), v);
  return buf;
}

// A pixel coordinate, to a tenth of a pixel. Clamped far outside any picture: a value a
// thousand ranges off the axis still draws (clipped) without a coordinate in the millions.
std::string px(double v) {
  if (std::isnan(v)) v = 0.0;  // not reached: callers pass finite data only
  return fixed(std::clamp(v, -1e5, 1e5), 1);
}

std::string quoted(std::string_view text) { return "'" + xml_escape(text) + "'"; }

double text_width(std::string_view s) { return static_cast<double>(s.size()) * kCharPx; }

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

// The axis' own bounds where it has them, the data's elsewhere, never empty or a point.
Resolved resolve(const Axis& a, const Range& data) {
  Resolved r;
  r.fixed_lo = a.min.has_value() && std::isfinite(*a.min);
  r.fixed_hi = a.max.has_value() && std::isfinite(*a.max) && (!r.fixed_lo || *a.max > *a.min);
  r.lo = r.fixed_lo ? *a.min : data.lo;
  r.hi = r.fixed_hi ? *a.max : data.hi;
  // Keep the span finite: data near the limits of a double would make it infinite.
  r.lo = std::max(r.lo, -1e300);
  r.hi = std::min(r.hi, 1e300);
  if (data.empty()) {
    if (!r.fixed_lo && !r.fixed_hi) {
      r.lo = 0.0;
      r.hi = 1.0;
    } else if (!r.fixed_hi) {
      r.hi = r.lo + 1.0;
    } else if (!r.fixed_lo) {
      r.lo = r.hi - 1.0;
    }
  }
  // One bound fixed beyond all the data: the other one a unit away.
  if (!(r.hi > r.lo) && r.fixed_lo != r.fixed_hi) {
    if (r.fixed_lo) r.hi = r.lo + 1.0;
    else r.lo = r.hi - 1.0;
  }
  // A single value (a constant series) or a span below the doubles' resolution there.
  if (!(r.hi - r.lo > 1e-9 * std::max(std::abs(r.lo), std::abs(r.hi)))) {
    const double pad = r.lo != 0.0 ? 0.1 * std::abs(r.lo) : 1.0;
    if (!r.fixed_lo) r.lo -= pad;
    if (!r.fixed_hi) r.hi += pad;
    if (!(r.hi > r.lo)) r.hi = r.lo + pad;
  }
  return r;
}

// The unfixed ends out to whole steps, so the axis ends on a tick. Widening can make the
// range take a larger step (0..0.34 goes to 0..0.35 in 0.05 steps, which is one tick too
// many, so 0.1 steps): then again with that step, until the step stays.
void widen_to_ticks(Resolved& r, int max_ticks) {
  for (int round = 0; round < 4; ++round) {
    const Step s = find_step(r.lo, r.hi, max_ticks);
    if (s.mantissa == 0) return;
    if (!r.fixed_lo) r.lo = s.tick(std::floor(r.lo / s.value() + kTickTolerance));
    if (!r.fixed_hi) r.hi = s.tick(std::ceil(r.hi / s.value() - kTickTolerance));
    const Step next = find_step(r.lo, r.hi, max_ticks);
    if (next.mantissa == s.mantissa && next.exponent == s.exponent) return;
  }
}

struct Ticks {
  std::vector<double> at;
  std::vector<std::string> labels;
  [[nodiscard]] double widest() const {
    double w = 0.0;
    for (const auto& l : labels) w = std::max(w, text_width(l));
    return w;
  }
};

Ticks numeric_ticks(const Step& s, double lo, double hi) {
  Ticks t;
  t.at = ticks_of(s, lo, hi);
  for (const double v : t.at) t.labels.push_back(tick_label(v, s.value()));
  return t;
}

// A numeric x axis across width_px: as many ticks as fit with their labels apart (at most
// 8), the range widened to them where the axis leaves it free. Returns the range and ticks.
std::pair<Resolved, Ticks> horizontal_axis(const Axis& a, const Range& data, double width_px) {
  Resolved r;
  Ticks t;
  for (int n = 8; n >= 2; --n) {
    r = resolve(a, data);
    widen_to_ticks(r, n);
    const Step s = find_step(r.lo, r.hi, n);
    t = numeric_ticks(s, r.lo, r.hi);
    const double spacing = s.mantissa == 0 ? width_px : s.value() / (r.hi - r.lo) * width_px;
    if (t.widest() + 2.0 * kCharPx <= spacing) break;
  }
  return {r, t};
}

// A y axis of plot_h pixels: at most one tick per 22 px (labels are 13 px high), at most 8.
int vertical_ticks(double plot_h) { return std::clamp(static_cast<int>(plot_h / 22.0), 2, 8); }

std::pair<Resolved, Ticks> vertical_axis(const Axis& a, Range data, double plot_h,
                                         const std::vector<std::pair<double, std::string>>& categories) {
  if (categories.empty()) {
    Resolved r = resolve(a, data);
    const int n = vertical_ticks(plot_h);
    widen_to_ticks(r, n);
    return {r, numeric_ticks(find_step(r.lo, r.hi, n), r.lo, r.hi)};
  }
  for (const auto& c : categories) data.add(c.first);
  if (!data.empty()) {
    data.lo -= 0.5;
    data.hi += 0.5;
  }
  const Resolved r = resolve(a, data);
  Ticks t;
  for (const auto& [v, name] : categories) {
    if (std::isfinite(v) && v >= r.lo && v <= r.hi) {
      t.at.push_back(v);
      t.labels.push_back(name);
    }
  }
  return {r, t};
}

struct LegendEntry {
  std::string label, colour;
  double width = 1.5;
  bool dashed = false;
  bool swatch = false;  // a filled square (a zone) instead of a line
  double opacity = 1.0;
  bool always = false;  // kept when the legend is too long (a reference line among many trucks)
};

double legend_width(const std::vector<LegendEntry>& entries, double total_width) {
  if (entries.empty()) return 16.0;
  double w = 0.0;
  for (const auto& e : entries) w = std::max(w, text_width(e.label));
  return std::min(12.0 + kLegendSamplePx + 6.0 + w + 10.0, 0.4 * total_width);
}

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

// One clip path per plot area; ids are unique within the document.
void begin_clip(Svg& svg, const Frame& f, int id) {
  svg.os() << "<clipPath id='plot" << id << "'><rect x='" << px(f.left) << "' y='" << px(f.top) << "' width='"
           << px(f.width) << "' height='" << px(f.height) << "'/></clipPath>\n<g clip-path='url(#plot" << id
           << ")'>\n";
}
void end_clip(Svg& svg) { svg.os() << "</g>\n"; }

// The frame, grid lines, tick marks and labels, and the axis titles of one plot area.
void draw_axes(Svg& svg, const Frame& f, const Ticks& xt, const Ticks& yt, const Axis& xa, const Axis& ya) {
  const double bottom = f.top + f.height, right = f.left + f.width;
  for (std::size_t i = 0; i < xt.at.size(); ++i) {
    const double x = f.X(xt.at[i]);
    svg.line(x, f.top, x, bottom, "#e6e6e6", 1.0);
    svg.line(x, bottom, x, bottom + kTickPx, "#333", 1.0);
    svg.text(x, bottom + kTickPx + kFontPx + 1.0, xt.labels[i], "middle");
  }
  for (std::size_t i = 0; i < yt.at.size(); ++i) {
    const double y = f.Y(yt.at[i]);
    svg.line(f.left, y, right, y, "#e6e6e6", 1.0);
    svg.line(f.left - kTickPx, y, f.left, y, "#333", 1.0);
    svg.text(f.left - kTickPx - 3.0, y + 0.35 * kFontPx, yt.labels[i], "end");
  }
  svg.os() << "<rect x='" << px(f.left) << "' y='" << px(f.top) << "' width='" << px(f.width) << "' height='"
           << px(f.height) << "' fill='none' stroke='#777'/>\n";
  svg.text(f.left + 0.5 * f.width, bottom + kTickPx + 2.0 * kFontPx + 8.0, axis_title(xa), "middle");
  const double yc = f.top + 0.5 * f.height;
  svg.text(16.0, yc, axis_title(ya), "middle", "transform='rotate(-90 16 " + px(yc) + ")'");
}

// Keeps the first and last point of a run and any point at least kDecimatePx from the
// last one kept.
std::vector<std::pair<double, double>> decimate(const std::vector<std::pair<double, double>>& run) {
  std::vector<std::pair<double, double>> out;
  for (std::size_t i = 0; i < run.size(); ++i) {
    const bool keep = out.empty() || i + 1 == run.size() || std::abs(run[i].first - out.back().first) >= kDecimatePx ||
                      std::abs(run[i].second - out.back().second) >= kDecimatePx;
    if (keep) out.push_back(run[i]);
  }
  return out;
}

void emit_run(Svg& svg, const std::vector<std::pair<double, double>>& run, const Series& s) {
  if (run.empty()) return;
  const auto pts = decimate(run);
  auto& os = svg.os();
  if (pts.size() == 1) {  // a lone point between gaps: a dot, or it would not show at all
    os << "<circle cx='" << px(pts[0].first) << "' cy='" << px(pts[0].second) << "' r='" << px(std::max(s.width, 1.0))
       << "' fill=" << quoted(s.colour) << "/>\n";
    return;
  }
  os << "<polyline fill='none' stroke=" << quoted(s.colour) << " stroke-width='" << px(s.width)
     << "' stroke-linejoin='round'";
  if (s.dashed) os << " stroke-dasharray='6,4'";
  os << " points='";
  for (std::size_t i = 0; i < pts.size(); ++i) os << (i ? " " : "") << px(pts[i].first) << ',' << px(pts[i].second);
  os << "'/>\n";
}

void draw_series(Svg& svg, const Frame& f, const Series& s, bool step) {
  const std::size_t n = std::min(s.x.size(), s.y.size());
  std::vector<std::pair<double, double>> run;
  double held = 0.0;  // step: the value held since the last point
  for (std::size_t k = 0; k < n; ++k) {
    const double x = s.x[k], y = s.y[k];
    const bool ok = std::isfinite(x) && std::isfinite(y);
    if (step && std::isfinite(x) && !run.empty()) run.emplace_back(f.X(x), f.Y(held));
    if (!ok) {
      emit_run(svg, run, s);
      run.clear();
      continue;
    }
    run.emplace_back(f.X(x), f.Y(y));
    held = y;
  }
  emit_run(svg, run, s);
}

void draw_entry(Svg& svg, const LegendEntry& e, double x0, double y) {
  if (e.swatch) {
    svg.os() << "<rect x='" << px(x0 + 4.0) << "' y='" << px(y - 11.0) << "' width='14' height='12' fill="
             << quoted(e.colour) << " opacity='" << fixed(e.opacity, 2) << "' stroke='#777'/>\n";
  } else {
    svg.line(x0, y - 4.0, x0 + kLegendSamplePx, y - 4.0, e.colour, std::max(e.width, 2.0), e.dashed);
  }
  svg.text(x0 + kLegendSamplePx + 6.0, y, e.label, "start", "fill=" + quoted(e.swatch ? "black" : e.colour));
}

void draw_legend(Svg& svg, const std::vector<LegendEntry>& entries, double x0, double top, double height) {
  if (entries.empty()) return;
  const auto rows = static_cast<std::size_t>(std::max(1.0, std::floor((height - 4.0) / kLegendRowPx)));
  double y = top + kFontPx + 2.0;
  if (entries.size() <= rows) {
    for (const auto& e : entries) {
      draw_entry(svg, e, x0, y);
      y += kLegendRowPx;
    }
    return;
  }
  // What does not fit is counted, not drawn over the next panel; the entries marked always
  // (reference lines) stay, after the count.
  const auto always = static_cast<std::size_t>(
      std::count_if(entries.begin(), entries.end(), [](const LegendEntry& e) { return e.always; }));
  const std::size_t room = rows > always + 1 ? rows - always - 1 : 0;
  std::size_t shown = 0, hidden = 0;
  for (const auto& e : entries) {
    if (e.always) continue;
    if (shown < room) {
      draw_entry(svg, e, x0, y);
      y += kLegendRowPx;
      ++shown;
    } else {
      ++hidden;
    }
  }
  svg.text(x0, y, "+ " + std::to_string(hidden) + " more");
  for (const auto& e : entries) {
    if (!e.always) continue;
    y += kLegendRowPx;
    draw_entry(svg, e, x0, y);
  }
}

std::vector<LegendEntry> panel_legend(const Panel& p) {
  std::vector<LegendEntry> out;
  for (const auto& s : p.series) {
    if (!s.label.empty()) out.push_back({s.label, s.colour, s.width, s.dashed, false, 1.0, false});
  }
  for (const auto& h : p.hlines) {
    if (!h.label.empty()) out.push_back({h.label, h.colour, 1.0, true, false, 1.0, true});
  }
  return out;
}

// Panel geometry (pixels from the panel's top).
constexpr double kTitleBaseline = 20.0;
constexpr double kPlotTop = 32.0;
constexpr double kBelowPlot = 46.0;  // tick marks, tick labels, the x axis title
constexpr double kMinPlotHeight = 40.0;

double plot_height(const Panel& p) { return std::max(kMinPlotHeight, p.height_px - kPlotTop - kBelowPlot); }

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int max_ticks) {
  return ticks_of(find_step(lo, hi, max_ticks), lo, hi);
}

double nice_step(double lo, double hi, int max_ticks) {
  const Step s = find_step(lo, hi, max_ticks);
  return s.mantissa == 0 ? 0.0 : s.value();
}

std::string tick_label(double value, double step) {
  if (!std::isfinite(value)) return "n/a";
  if (std::abs(value) >= 1e15) return general(value, 6);
  // As many decimals as the step has: 0.25 needs 2, 0.2 one, 5 none.
  int decimals = 0;
  if (std::isfinite(step) && step > 0.0) {
    while (decimals < 15) {
      const double scaled = step * pow10i(decimals);
      if (std::abs(scaled - std::round(scaled)) <= 1e-9 * scaled) break;
      ++decimals;
    }
  }
  return fixed(value, decimals);
}

std::string round_for_title(double value, int significant) {
  if (!std::isfinite(value)) return "n/a";
  if (value == 0.0) return "0";
  const int sig = std::clamp(significant, 1, 15);
  const double a = std::abs(value);
  if (a >= 1e15 || a < 1e-6) return general(value, sig);
  const int magnitude = static_cast<int>(std::floor(std::log10(a)));
  const int decimals = sig - 1 - magnitude;
  if (decimals < 0) {  // 1234.5 to 3 digits: 1230
    const double unit = pow10i(-decimals);
    return fixed(std::round(value / unit) * unit, 0);
  }
  std::string s = fixed(value, decimals);
  if (s.find('.') != std::string::npos) {
    s.erase(s.find_last_not_of('0') + 1);
    if (s.back() == '.') s.pop_back();
  }
  return s == "-0" ? "0" : s;
}

std::string axis_title(const Axis& a) {
  if (a.unit.empty()) return a.label;
  if (a.label.empty()) return "[" + a.unit + "]";
  return a.label + " [" + a.unit + "]";
}

std::string xml_escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '\'': out += "&apos;"; break;
      case '"': out += "&quot;"; break;
      default:
        // Control characters other than tab, newline and return are not allowed in XML 1.0,
        // not even as character references.
        if (static_cast<unsigned char>(c) >= 0x20 || c == '\t' || c == '\n' || c == '\r') out += c;
    }
  }
  return out;
}

std::string render_panels(const std::vector<Panel>& panels, double width_px) {
  const double W = std::isfinite(width_px) ? std::clamp(width_px, 200.0, 20000.0) : 1000.0;
  // One legend column and one left margin for every panel, so the plot areas line up.
  double legend_w = 16.0;
  std::vector<std::vector<LegendEntry>> legends;
  for (const auto& p : panels) {
    legends.push_back(panel_legend(p));
    legend_w = std::max(legend_w, legend_width(legends.back(), W));
  }
  struct Laid {
    Resolved yr;
    Ticks yt;
    Range xdata;
  };
  std::vector<Laid> laid;
  double left = 40.0;
  for (const auto& p : panels) {
    Laid l;
    Range ydata;
    for (const auto& s : p.series) {
      for (std::size_t k = 0; k < std::min(s.x.size(), s.y.size()); ++k) {
        if (std::isfinite(s.x[k]) && std::isfinite(s.y[k])) {
          l.xdata.add(s.x[k]);
          ydata.add(s.y[k]);
        }
      }
    }
    for (const auto& h : p.hlines) ydata.add(h.y);
    std::tie(l.yr, l.yt) = vertical_axis(p.y, ydata, plot_height(p), p.y_categories);
    left = std::max(left, 26.0 + l.yt.widest() + kTickPx + 8.0);
    laid.push_back(std::move(l));
  }
  left = std::min(left, 0.4 * W);
  const double plot_w = std::max(40.0, W - left - legend_w);

  double H = 0.0;
  for (const auto& p : panels) H += plot_height(p) + kPlotTop + kBelowPlot;
  if (panels.empty()) H = 40.0;
  Svg svg(W, H);
  double top = 0.0;
  for (std::size_t i = 0; i < panels.size(); ++i) {
    const Panel& p = panels[i];
    const auto [xr, xt] = horizontal_axis(p.x, laid[i].xdata, plot_w);
    Frame f{left, top + kPlotTop, plot_w, plot_height(p), xr.lo, xr.hi, laid[i].yr.lo, laid[i].yr.hi};
    svg.text(left, top + kTitleBaseline, p.title, "start", "font-size='14'");
    draw_axes(svg, f, xt, laid[i].yt, p.x, p.y);
    begin_clip(svg, f, static_cast<int>(i));
    for (const auto& h : p.hlines) {
      if (std::isfinite(h.y)) svg.line(f.left, f.Y(h.y), f.left + f.width, f.Y(h.y), h.colour, 1.0, true);
    }
    for (const auto& s : p.series) draw_series(svg, f, s, s.step);
    end_clip(svg);
    draw_legend(svg, legends[i], left + plot_w + 12.0, f.top, f.height);
    top += f.height + kPlotTop + kBelowPlot;
  }
  return svg.finish();
}

std::string render_map(const MapFigure& m) {
  const double W = std::isfinite(m.width_px) ? std::clamp(m.width_px, 200.0, 20000.0) : 1000.0;
  Range xd, yd;
  const auto grow = [&](double x, double y) {
    if (std::isfinite(x) && std::isfinite(y)) {
      xd.add(x);
      yd.add(y);
    }
  };
  for (const auto& r : m.rects) {
    grow(r.x0, r.y0);
    grow(r.x1, r.y1);
  }
  for (const auto& s : m.segments) {
    grow(s.x0, s.y0);
    grow(s.x1, s.y1);
  }
  for (const auto& d : m.discs) {
    grow(d.x - d.r, d.y - d.r);
    grow(d.x + d.r, d.y + d.r);
  }
  for (const auto& s : m.paths) {
    for (std::size_t k = 0; k < std::min(s.x.size(), s.y.size()); ++k) grow(s.x[k], s.y[k]);
  }
  for (const auto& mk : m.markers) grow(mk.x, mk.y);
  Resolved xr = resolve(m.x, xd), yr = resolve(m.y, yd);
  // 5 % of the larger span on every side the axes leave free, the same on both axes.
  const double pad = 0.05 * std::max(xr.hi - xr.lo, yr.hi - yr.lo);
  if (!xr.fixed_lo) xr.lo -= pad;
  if (!xr.fixed_hi) xr.hi += pad;
  if (!yr.fixed_lo) yr.lo -= pad;
  if (!yr.fixed_hi) yr.hi += pad;

  std::vector<LegendEntry> legend;
  for (const auto& s : m.paths) {
    if (!s.label.empty()) legend.push_back({s.label, s.colour, s.width, s.dashed, false, 1.0, false});
  }
  for (std::size_t i = 0; i < m.rects.size(); ++i) {  // each zone kind once, in its first colour
    const auto& r = m.rects[i];
    const bool seen = std::any_of(m.rects.begin(), m.rects.begin() + static_cast<std::ptrdiff_t>(i),
                                  [&](const Rect& q) { return q.title == r.title; });
    if (!r.title.empty() && !seen) legend.push_back({r.title, r.fill, 1.0, false, true, r.opacity, false});
  }
  const double legend_w = legend_width(legend, W);
  // The left margin from the y labels of the range before equal scale widens it (that
  // changes the labels' length by a digit at most; the margin has room for it).
  const Ticks ytry = numeric_ticks(find_step(yr.lo, yr.hi, 8), yr.lo, yr.hi);
  const double left = std::min(0.4 * W, 26.0 + ytry.widest() + kCharPx + kTickPx + 8.0);
  const double plot_w = std::max(40.0, W - left - legend_w);
  const double xspan = xr.hi - xr.lo, yspan = yr.hi - yr.lo;
  const double plot_h = std::clamp(plot_w * yspan / xspan, 240.0, 1400.0);
  // Equal scale: pixels per metre the smaller of the two fits; the other axis grows about
  // its centre.
  const double scale = std::min(plot_w / xspan, plot_h / yspan);
  const double xc = 0.5 * (xr.lo + xr.hi), yc = 0.5 * (yr.lo + yr.hi);
  Frame f{left, kPlotTop, plot_w, plot_h, xc - 0.5 * plot_w / scale, xc + 0.5 * plot_w / scale,
          yc - 0.5 * plot_h / scale, yc + 0.5 * plot_h / scale};

  // One step on both axes, so the grid is made of squares; the x axis' labels decide it.
  Step step;
  Ticks xt;
  for (int n = 8; n >= 2; --n) {
    step = find_step(f.x0, f.x1, n);
    xt = numeric_ticks(step, f.x0, f.x1);
    if (step.mantissa == 0 || xt.widest() + 2.0 * kCharPx <= step.value() * scale) break;
  }
  const Ticks yt = numeric_ticks(step, f.y0, f.y1);

  Svg svg(W, kPlotTop + plot_h + kBelowPlot);
  svg.text(left, kTitleBaseline, m.title, "start", "font-size='14'");
  draw_axes(svg, f, xt, yt, m.x, m.y);
  begin_clip(svg, f, 0);
  auto& os = svg.os();
  for (const auto& r : m.rects) {
    if (!std::isfinite(r.x0) || !std::isfinite(r.x1) || !std::isfinite(r.y0) || !std::isfinite(r.y1)) continue;
    const double x0 = f.X(std::min(r.x0, r.x1)), x1 = f.X(std::max(r.x0, r.x1));
    const double y0 = f.Y(std::max(r.y0, r.y1)), y1 = f.Y(std::min(r.y0, r.y1));
    os << "<rect x='" << px(x0) << "' y='" << px(y0) << "' width='" << px(x1 - x0) << "' height='" << px(y1 - y0)
       << "' fill=" << quoted(r.fill) << " opacity='" << fixed(r.opacity, 2) << "'>";
    if (!r.title.empty()) os << "<title>" << xml_escape(r.title) << "</title>";
    os << "</rect>\n";
  }
  for (const auto& s : m.segments) {
    if (std::isfinite(s.x0) && std::isfinite(s.y0) && std::isfinite(s.x1) && std::isfinite(s.y1)) {
      svg.line(f.X(s.x0), f.Y(s.y0), f.X(s.x1), f.Y(s.y1), s.colour, s.width);
    }
  }
  for (const auto& d : m.discs) {
    if (std::isfinite(d.x) && std::isfinite(d.y) && std::isfinite(d.r)) {
      os << "<circle cx='" << px(f.X(d.x)) << "' cy='" << px(f.Y(d.y)) << "' r='" << px(std::abs(d.r) * scale)
         << "' fill=" << quoted(d.fill) << "/>\n";
    }
  }
  for (const auto& s : m.paths) draw_series(svg, f, s, false);
  for (const auto& mk : m.markers) {
    if (std::isfinite(mk.x) && std::isfinite(mk.y)) {
      os << "<circle cx='" << px(f.X(mk.x)) << "' cy='" << px(f.Y(mk.y)) << "' r='" << px(mk.radius_px)
         << "' fill=" << quoted(mk.colour) << "/>\n";
    }
  }
  end_clip(svg);
  draw_legend(svg, legend, left + plot_w + 12.0, f.top, f.height);
  return svg.finish();
}

void write_file(const std::string& path, const std::string& svg) {
  errno = 0;
  std::ofstream o(path, std::ios::binary | std::ios::trunc);
  if (o) o << svg;
  if (o) o.close();
  if (!o) {
    const int err = errno;
    throw std::runtime_error("cannot write the picture '" + path + "'" +
                             (err != 0 ? std::string(": ") + std::strerror(err) : std::string()));
  }
}

const char* truck_colour(std::size_t truck) {
  static constexpr const char* kColours[] = {"#d62728", "#1f77b4", "#2ca02c", "#ff7f0e",
                                             "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  return kColours[truck % std::size(kColours)];
}

}  // namespace convoy::plot
