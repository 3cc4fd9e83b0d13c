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

#include "detail.hpp"

namespace convoy::plot {

using namespace detail;

namespace {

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

}  // namespace convoy::plot
