// Drawing: axis ranges and ticks, the frame and grid, series as clipped polylines, legends,
// and the SVG text itself.
#include "detail.hpp"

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

namespace convoy::plot::detail {

// A pixel coordinate, to a tenth of a pixel. Clamped far outside any picture: a value a
// thousand ranges off the axis still draws (clipped) without a coordinate in the millions.
std::string px(double v) {
  if (std::isnan(v)) v = 0.0;  // not reached: callers pass finite data only
  return fixed(std::clamp(v, -1e5, 1e5), 1);
}

std::string quoted(std::string_view text) { return "'" + xml_escape(text) + "'"; }

double text_width(std::string_view s) { return static_cast<double>(s.size()) * kCharPx; }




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


double legend_width(const std::vector<LegendEntry>& entries, double total_width) {
  if (entries.empty()) return 16.0;
  double w = 0.0;
  for (const auto& e : entries) w = std::max(w, text_width(e.label));
  return std::min(12.0 + kLegendSamplePx + 6.0 + w + 10.0, 0.4 * total_width);
}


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


}  // namespace convoy::plot::detail
