// The SVG plots (app/plot): ticks, labels and titles as numbers a reader can read, lines
// broken at non-finite points, escaped text and well-formed XML; and convoy-sim's pictures
// drawn through it.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "convoy/config/controller_config.hpp"
#include "convoy/plot/svg_plot.hpp"
#include "convoy/sim/report.hpp"
#include "convoy/sim/simulator.hpp"

using namespace convoy;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Why `doc` is not well-formed XML, or "" when it is: one root element, every start tag
// closed in order, attributes quoted, no '<' in an attribute or in text, and '&' only as
// one of the five entities or a character reference. Enough for what svg_plot writes (no
// CDATA, no DOCTYPE); a real parser would accept everything this accepts.
std::string xml_problem(const std::string& doc) {
  std::vector<std::string> open;
  int roots = 0;
  const auto name_char = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' || c == ':' || c == '.';
  };
  const auto entity_ok = [&](std::size_t i) {  // doc[i] == '&'
    static const std::regex entity("&(amp|lt|gt|apos|quot|#[0-9]+|#x[0-9a-fA-F]+);");
    return std::regex_search(doc.begin() + static_cast<std::ptrdiff_t>(i), doc.end(), entity,
                             std::regex_constants::match_continuous);
  };
  std::size_t i = 0;
  while (i < doc.size()) {
    const char c = doc[i];
    if (c == '&' && !entity_ok(i)) return "bad '&' at " + std::to_string(i);
    if (c != '<') {
      if (open.empty() && !std::isspace(static_cast<unsigned char>(c))) {
        return "text outside the root at " + std::to_string(i);
      }
      ++i;
      continue;
    }
    if (doc.compare(i, 4, "<!--") == 0) {
      const auto end = doc.find("-->", i);
      if (end == std::string::npos) return "unclosed comment";
      i = end + 3;
      continue;
    }
    if (doc.compare(i, 2, "<?") == 0) {
      const auto end = doc.find("?>", i);
      if (end == std::string::npos) return "unclosed declaration";
      i = end + 2;
      continue;
    }
    const bool closing = doc.compare(i, 2, "</") == 0;
    std::size_t j = i + (closing ? 2 : 1);
    const std::size_t name_start = j;
    while (j < doc.size() && name_char(doc[j])) ++j;
    const std::string name = doc.substr(name_start, j - name_start);
    if (name.empty()) return "a tag without a name at " + std::to_string(i);
    if (closing) {
      while (j < doc.size() && std::isspace(static_cast<unsigned char>(doc[j]))) ++j;
      if (j >= doc.size() || doc[j] != '>') return "bad end tag </" + name;
      if (open.empty() || open.back() != name) {
        return "</" + name + "> closes " + (open.empty() ? "nothing" : "<" + open.back() + ">");
      }
      open.pop_back();
      i = j + 1;
      continue;
    }
    // Attributes: name = 'value' or name = "value".
    bool self_closing = false;
    for (;;) {
      while (j < doc.size() && std::isspace(static_cast<unsigned char>(doc[j]))) ++j;
      if (j >= doc.size()) return "unterminated <" + name;
      if (doc[j] == '>') break;
      if (doc.compare(j, 2, "/>") == 0) {
        self_closing = true;
        ++j;
        break;
      }
      const std::size_t a = j;
      while (j < doc.size() && name_char(doc[j])) ++j;
      if (j == a) return "bad attribute in <" + name + "> at " + std::to_string(j);
      if (j >= doc.size() || doc[j] != '=') return "attribute without a value in <" + name + ">";
      ++j;
      if (j >= doc.size() || (doc[j] != '\'' && doc[j] != '"')) return "unquoted attribute in <" + name + ">";
      const char q = doc[j];
      const auto end = doc.find(q, j + 1);
      if (end == std::string::npos) return "unterminated attribute in <" + name + ">";
      for (std::size_t k = j + 1; k < end; ++k) {
        if (doc[k] == '<') return "'<' in an attribute of <" + name + ">";
        if (doc[k] == '&' && !entity_ok(k)) return "bad '&' in an attribute of <" + name + ">";
      }
      j = end + 1;
    }
    if (open.empty() && ++roots > 1) return "a second root element <" + name + ">";
    if (!self_closing) open.push_back(name);
    i = j + 1;
  }
  if (!open.empty()) return "<" + open.back() + "> never closed";
  if (roots != 1) return "no root element";
  return "";
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// The points attributes of every <polyline>, as (x, y) pixel pairs. Found by hand, not by
// std::regex: libstdc++'s regex recurses per character and overflows the stack on a
// polyline of a few thousand points.
std::vector<std::vector<std::pair<double, double>>> polylines(const std::string& svg) {
  std::vector<std::vector<std::pair<double, double>>> out;
  for (auto at = svg.find("<polyline"); at != std::string::npos; at = svg.find("<polyline", at + 1)) {
    const auto attr = svg.find(" points='", at);
    if (attr == std::string::npos || attr > svg.find('>', at)) continue;
    const auto begin = attr + 9, end = svg.find('\'', begin);
    std::istringstream in(svg.substr(begin, end - begin));
    std::vector<std::pair<double, double>> pts;
    double x = 0, y = 0;
    char comma = 0;
    while (in >> x >> comma >> y) pts.emplace_back(x, y);
    out.push_back(pts);
  }
  return out;
}

// The contents of every <text> element, as written (still escaped).
std::vector<std::string> texts(const std::string& svg) {
  std::vector<std::string> out;
  for (auto at = svg.find("<text"); at != std::string::npos; at = svg.find("<text", at + 1)) {
    const auto begin = svg.find('>', at) + 1, end = svg.find("</text>", begin);
    out.push_back(svg.substr(begin, end - begin));
  }
  return out;
}

bool is_number(const std::string& s) {
  static const std::regex number("-?[0-9]+(\\.[0-9]+)?");
  return std::regex_match(s, number);
}

// A 1-2-5 step: 1, 2 or 5 times a power of ten.
bool one_two_five(double step) {
  if (!(step > 0)) return false;
  const double e = std::floor(std::log10(step) + 1e-9);
  const double m = step / std::pow(10.0, e);
  return std::abs(m - 1) < 1e-9 || std::abs(m - 2) < 1e-9 || std::abs(m - 5) < 1e-9;
}

plot::Panel time_panel() {
  plot::Panel p;
  p.title = "gap";
  p.x = {"t", "s", 0.0, 30.0};
  p.y = {"gap", "m", std::nullopt, std::nullopt};
  return p;
}

}  // namespace

TEST(PlotTicks, ChoosesOneTwoFiveStepsWithinTheRange) {
  EXPECT_EQ(plot::nice_ticks(0.0, 17.3), (std::vector<double>{0, 5, 10, 15}));
  EXPECT_EQ(plot::nice_ticks(0.0, 1.0), (std::vector<double>{0, 0.2, 0.4, 0.6, 0.8, 1.0}));
  EXPECT_EQ(plot::nice_ticks(-3.7, 12.2), (std::vector<double>{-2, 0, 2, 4, 6, 8, 10, 12}));
  EXPECT_EQ(plot::nice_ticks(0.001, 0.004), (std::vector<double>{0.001, 0.0015, 0.002, 0.0025, 0.003, 0.0035, 0.004}));
  EXPECT_EQ(plot::nice_ticks(0.0, 1.2e6), (std::vector<double>{0, 2e5, 4e5, 6e5, 8e5, 1e6, 1.2e6}));
  EXPECT_EQ(plot::nice_ticks(59.9, 60.1), (std::vector<double>{59.9, 59.95, 60, 60.05, 60.1}));
  EXPECT_EQ(plot::nice_ticks(0.0, 30.0), (std::vector<double>{0, 5, 10, 15, 20, 25, 30}));
  EXPECT_EQ(plot::nice_ticks(0.0, 10.0, 3), (std::vector<double>{0, 5, 10}));
  EXPECT_EQ(plot::nice_step(0.0, 17.3), 5.0);
}

TEST(PlotTicks, EveryRangeGetsAFewEvenlySpacedTicksCoveringIt) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> exponent(-5.0, 7.0), unit(-1.0, 1.0);
  for (int n = 0; n < 2000; ++n) {
    const double scale = std::pow(10.0, exponent(rng));
    double lo = unit(rng) * scale, hi = unit(rng) * scale;
    if (hi < lo) std::swap(lo, hi);
    if (!(hi - lo > 1e-4 * scale)) continue;
    const auto t = plot::nice_ticks(lo, hi);
    const double step = plot::nice_step(lo, hi);
    SCOPED_TRACE(::testing::Message() << "[" << lo << ", " << hi << "] step " << step);
    ASSERT_TRUE(one_two_five(step));
    // At most 8; at least 3, since the next smaller step gave more than 8.
    ASSERT_GE(t.size(), 3u);
    ASSERT_LE(t.size(), 8u);
    for (std::size_t k = 0; k < t.size(); ++k) {
      EXPECT_GE(t[k], lo - 1e-6 * step);
      EXPECT_LE(t[k], hi + 1e-6 * step);
      if (k > 0) {
        EXPECT_NEAR(t[k] - t[k - 1], step, 1e-9 * std::max(step, std::abs(t[k])));
      }
    }
    // Covers the range: no gap of a whole step left at either end.
    EXPECT_LT(t.front() - lo, step);
    EXPECT_LT(hi - t.back(), step);
    // Labels without float noise: exactly the decimals a 1-2-5 step of 10^-k has (k), the
    // tick's value when read back, and no negative zero.
    const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
    for (const double v : t) {
      const std::string l = plot::tick_label(v, step);
      ASSERT_TRUE(is_number(l)) << l;
      const auto dot = l.find('.');
      ASSERT_EQ(dot == std::string::npos ? 0 : static_cast<int>(l.size() - dot - 1), decimals) << l;
      ASSERT_NEAR(std::stod(l), v, 1e-9 * step) << l;
      if (l[0] == '-') {
        ASSERT_NE(std::stod(l), 0.0) << l;
      }
    }
  }
}

TEST(PlotTicks, DegenerateRangesGiveNoTicksOrOne) {
  EXPECT_TRUE(plot::nice_ticks(kNaN, 1.0).empty());
  EXPECT_TRUE(plot::nice_ticks(0.0, kInf).empty());
  EXPECT_TRUE(plot::nice_ticks(5.0, 3.0).empty());
  EXPECT_EQ(plot::nice_ticks(3.0, 3.0), (std::vector<double>{3.0}));
  EXPECT_EQ(plot::nice_ticks(0.0, 0.0), (std::vector<double>{0.0}));
  EXPECT_EQ(plot::nice_step(kNaN, 1.0), 0.0);
}

TEST(PlotTicks, LabelsHaveTheStepsDecimalsAndNoNegativeZero) {
  EXPECT_EQ(plot::tick_label(0.1 + 0.2, 0.1), "0.3");
  EXPECT_EQ(plot::tick_label(3 * 0.1, 0.1), "0.3");
  EXPECT_EQ(plot::tick_label(0.30000000000000004, 0.05), "0.30");
  EXPECT_EQ(plot::tick_label(15.0, 5.0), "15");
  EXPECT_EQ(plot::tick_label(-0.0, 1.0), "0");
  EXPECT_EQ(plot::tick_label(-1e-17, 0.2), "0.0");
  EXPECT_EQ(plot::tick_label(0.75, 0.25), "0.75");
  EXPECT_EQ(plot::tick_label(1.2e6, 2e5), "1200000");
  EXPECT_EQ(plot::tick_label(kNaN, 1.0), "n/a");
}

TEST(PlotText, TitlesRoundToSignificantDigits) {
  EXPECT_EQ(plot::round_for_title(2.61369), "2.61");
  EXPECT_EQ(plot::round_for_title(2.61369, 2), "2.6");
  EXPECT_EQ(plot::round_for_title(6.0), "6");
  EXPECT_EQ(plot::round_for_title(0.5), "0.5");
  EXPECT_EQ(plot::round_for_title(2.5), "2.5");
  EXPECT_EQ(plot::round_for_title(1234.5), "1230");
  EXPECT_EQ(plot::round_for_title(9.996), "10");
  EXPECT_EQ(plot::round_for_title(0.0123456), "0.0123");
  EXPECT_EQ(plot::round_for_title(-0.0004), "-0.0004");
  EXPECT_EQ(plot::round_for_title(-3.14159), "-3.14");
  EXPECT_EQ(plot::round_for_title(0.0), "0");
  EXPECT_EQ(plot::round_for_title(-0.0), "0");
  EXPECT_EQ(plot::round_for_title(kNaN), "n/a");
  EXPECT_EQ(plot::round_for_title(kInf), "n/a");
  EXPECT_EQ(plot::round_for_title(-kInf), "n/a");
}

TEST(PlotText, AxisTitlesCarryTheirUnit) {
  EXPECT_EQ(plot::axis_title({"t", "s", std::nullopt, std::nullopt}), "t [s]");
  EXPECT_EQ(plot::axis_title({"mode", "", std::nullopt, std::nullopt}), "mode");
  plot::Panel p = time_panel();
  p.series.push_back({"truck 2", "#1f77b4", {0, 10, 20}, {3, 3.2, 3.1}});
  const std::string svg = plot::render_panels({p});
  EXPECT_TRUE(contains(svg, ">t [s]</text>"));
  EXPECT_TRUE(contains(svg, ">gap [m]</text>"));
}

TEST(PlotText, EveryTextIsEscaped) {
  EXPECT_EQ(plot::xml_escape("a < b & c > 'd' \"e\""), "a &lt; b &amp; c &gt; &apos;d&apos; &quot;e&quot;");
  EXPECT_EQ(plot::xml_escape(std::string("bell\a, tab\t")), "bell, tab\t");
  plot::Panel p = time_panel();
  p.title = "e_m1 < 0.2 & \"ok\"";
  p.x.label = "t<sub>";
  p.y.unit = "m'";
  p.series.push_back({"<truck & 2>", "red' onload='x", {0, 1}, {0, 1}});
  p.hlines.push_back({0.5, "limit > 'x'", "black"});
  p.y_categories = {{0, "A&B"}, {1, "<C>"}};
  const std::string svg = plot::render_panels({p});
  EXPECT_EQ(xml_problem(svg), "");
  EXPECT_TRUE(contains(svg, "e_m1 &lt; 0.2 &amp; &quot;ok&quot;"));
  EXPECT_TRUE(contains(svg, "&lt;truck &amp; 2&gt;"));
  EXPECT_TRUE(contains(svg, "red&apos; onload=&apos;x"));
  EXPECT_TRUE(contains(svg, ">A&amp;B</text>"));
  EXPECT_FALSE(contains(svg, "<truck"));
  EXPECT_FALSE(contains(svg, "<sub>"));

  plot::MapFigure m;
  m.title = "room <1> & 'friends'";
  m.rects.push_back({0, 0, 1, 1, "#9ecae1", "puddle & <mud>", 0.7});
  m.paths.push_back({"truck \"1\"", "#d62728", {0, 1}, {0, 1}});
  const std::string map = plot::render_map(m);
  EXPECT_EQ(xml_problem(map), "");
  EXPECT_TRUE(contains(map, "<title>puddle &amp; &lt;mud&gt;</title>"));
  EXPECT_TRUE(contains(map, "room &lt;1&gt; &amp; &apos;friends&apos;"));
}

TEST(PlotXml, TheCheckerRefusesWhatIsNotWellFormed) {  // the checker the tests rely on
  EXPECT_EQ(xml_problem("<svg a='1'><g><line/></g></svg>\n"), "");
  EXPECT_NE(xml_problem("<svg><g></svg>"), "");
  EXPECT_NE(xml_problem("<svg><g>"), "");
  EXPECT_NE(xml_problem("<svg a=1/>"), "");
  EXPECT_NE(xml_problem("<svg a='<'/>"), "");
  EXPECT_NE(xml_problem("<svg>a & b</svg>"), "");
  EXPECT_NE(xml_problem("<svg/><svg/>"), "");
  EXPECT_NE(xml_problem(""), "");
}

TEST(PlotLines, NonFinitePointsBreakTheLineAndNeverReachTheSvg) {
  plot::Panel p = time_panel();
  p.series.push_back({"a", "#d62728", {0, 5, 10, 15, 20, 25}, {1, 2, kNaN, 3, 4, 5}});
  p.series.push_back({"b", "#1f77b4", {0, 5, kInf, 15, 20}, {2, 2, 2, 2, 2}});
  p.series.push_back({"c", "#2ca02c", {0, 5, 10}, {-kInf, 7, kNaN}});  // one lone finite point
  const std::string svg = plot::render_panels({p});
  EXPECT_EQ(xml_problem(svg), "");
  const auto lines = polylines(svg);
  ASSERT_EQ(lines.size(), 4u);  // a: 2 parts, b: 2 parts; c's lone point is a dot
  EXPECT_EQ(lines[0].size(), 2u);
  EXPECT_EQ(lines[1].size(), 3u);
  EXPECT_TRUE(contains(svg, "<circle"));
  for (const char* bad : {"nan", "inf"}) EXPECT_FALSE(contains(lower(svg), bad)) << bad;
}

TEST(PlotLines, StepSeriesHoldEachValueUntilTheNextX) {
  plot::Panel p = time_panel();
  p.y_categories = {{0, "INIT"}, {1, "WAIT_NEIGHBOURS"}, {2, "CONVOY"}, {3, "SAFE_STOP"}};
  p.series.push_back({"truck 1", "#d62728", {0, 10, 20, 25}, {0, 2, 3, kNaN}, 1.5, false, true});
  const std::string svg = plot::render_panels({p});
  EXPECT_EQ(xml_problem(svg), "");
  const auto lines = polylines(svg);
  ASSERT_EQ(lines.size(), 1u);
  const auto& pts = lines[0];
  // (0,0) (10,0) (10,2) (20,2) (20,3) (25,3): the NaN at 25 s ends the hold there.
  ASSERT_EQ(pts.size(), 6u);
  for (std::size_t k = 1; k < pts.size(); ++k) {
    const bool horizontal = pts[k].second == pts[k - 1].second, vertical = pts[k].first == pts[k - 1].first;
    EXPECT_TRUE(horizontal != vertical) << "segment " << k;
    EXPECT_EQ(horizontal, k % 2 == 1) << "segment " << k;
  }
  EXPECT_GT(pts[5].first, pts[4].first);
  // Named ticks instead of numbers.
  const auto t = texts(svg);
  for (const char* name : {"INIT", "WAIT_NEIGHBOURS", "CONVOY", "SAFE_STOP"}) {
    EXPECT_NE(std::find(t.begin(), t.end(), name), t.end()) << name;
  }
  // The same points as a plain series are joined directly.
  p.series[0].step = false;
  ASSERT_EQ(polylines(plot::render_panels({p}))[0].size(), 3u);
}

TEST(PlotPanels, TicksOnBothAxesAndALegendInTheSeriesColours) {
  plot::Panel p = time_panel();
  p.series.push_back({"truck 2", "#1f77b4", {0, 10, 20, 30}, {3.0, 3.4, 2.9, 3.2}});
  p.series.push_back({"truck 3", "#2ca02c", {0, 10, 20, 30}, {3.1, 3.3, 3.0, 3.2}, 1.5, true});
  p.hlines.push_back({3.2, "desired", "black"});
  const std::string svg = plot::render_panels({p, p}, 900);
  EXPECT_EQ(xml_problem(svg), "");
  EXPECT_TRUE(contains(svg, "width='900.0'"));
  const auto t = texts(svg);
  for (const char* x : {"0", "5", "10", "15", "20", "25", "30"}) {  // the fixed x range 0..30 s
    EXPECT_EQ(std::count(t.begin(), t.end(), x), 2) << x;
  }
  // y from the data (2.9..3.4) out to whole steps, labels with the step's decimals.
  int y_numbers = 0;
  for (const auto& s : t) y_numbers += is_number(s) && contains(s, ".");
  EXPECT_GE(y_numbers, 2 * 4);
  EXPECT_TRUE(contains(svg, "fill='#1f77b4'>truck 2</text>"));
  EXPECT_TRUE(contains(svg, "fill='#2ca02c'>truck 3</text>"));
  EXPECT_TRUE(contains(svg, ">desired</text>"));
  EXPECT_TRUE(contains(svg, "stroke-dasharray"));
  EXPECT_EQ(std::count(t.begin(), t.end(), "gap"), 2);
}

TEST(PlotPanels, ManyPointsAreThinnedToWhatThePixelsShow) {
  plot::Panel p = time_panel();
  plot::Series s{"", "black", {}, {}};
  for (int k = 0; k <= 30000; ++k) {
    s.x.push_back(k * 0.001);
    s.y.push_back(std::sin(k * 0.001));
  }
  p.series.push_back(s);
  const std::string svg = plot::render_panels({p});
  const auto lines = polylines(svg);
  ASSERT_EQ(lines.size(), 1u);
  // A point per half pixel of the line's way at most (about 900 px across, a few sine
  // periods up and down 160 px), not one per sample; the ends stay.
  EXPECT_LT(lines[0].size(), 5000u);
  EXPECT_GT(lines[0].size(), 900u);
  const auto right_end = lines[0].back().first - lines[0].front().first;
  EXPECT_GT(right_end, 800.0);
}

TEST(PlotPanels, ALegendTooLongForItsPanelCountsTheRestAndKeepsTheReferenceLines) {
  plot::Panel p = time_panel();
  for (int i = 2; i <= 30; ++i) p.series.push_back({"truck " + std::to_string(i), "#1f77b4", {0, 30}, {3, 3}});
  p.hlines.push_back({3.2, "desired 3.2 m", "black"});
  const std::string svg = plot::render_panels({p});
  const auto t = texts(svg);
  EXPECT_NE(std::find(t.begin(), t.end(), "truck 2"), t.end());
  EXPECT_EQ(std::find(t.begin(), t.end(), "truck 30"), t.end());
  EXPECT_NE(std::find(t.begin(), t.end(), "desired 3.2 m"), t.end());
  const auto more = std::find_if(t.begin(), t.end(), [](const std::string& s) { return contains(s, " more"); });
  ASSERT_NE(more, t.end());
  // Shown and counted add up to the 29 trucks.
  const auto shown = std::count_if(t.begin(), t.end(), [](const std::string& s) { return s.rfind("truck ", 0) == 0; });
  EXPECT_EQ(*more, "+ " + std::to_string(29 - shown) + " more");
}

TEST(PlotPanels, EmptyPanelsAndSeriesRenderWithAFallbackRange) {
  plot::Panel x_only, no_point;
  x_only.series.push_back({"x only", "red", {1, 2}, {}});
  no_point.series.push_back({"no point", "red", {kNaN}, {kNaN}});
  for (const std::string& svg : {plot::render_panels({}), plot::render_panels({plot::Panel{}}),
                                 plot::render_panels({x_only}), plot::render_panels({no_point})}) {
    EXPECT_EQ(xml_problem(svg), "") << svg;
    EXPECT_FALSE(contains(lower(svg), "nan") || contains(lower(svg), "inf")) << svg;
  }
  const auto t = texts(plot::render_panels({plot::Panel{}}));
  EXPECT_NE(std::find(t.begin(), t.end(), "0.0"), t.end());
  EXPECT_NE(std::find(t.begin(), t.end(), "1.0"), t.end());
  // A constant series: a range around it, not a division by zero.
  plot::Panel c;
  c.series.push_back({"flat", "red", {0, 1, 2}, {4, 4, 4}});
  const std::string flat = plot::render_panels({c});
  EXPECT_EQ(xml_problem(flat), "");
  EXPECT_FALSE(contains(lower(flat), "nan"));
  ASSERT_EQ(polylines(flat).size(), 1u);
  EXPECT_EQ(polylines(flat)[0].size(), 3u);
}

TEST(PlotMap, EqualScaleTicksInMetresZonesAndLegend) {
  plot::MapFigure m;
  m.title = "room";
  m.segments.push_back({0, 0, 40, 0, "black", 3});
  m.segments.push_back({0, 0, 0, 10, "black", 3});
  m.discs.push_back({20, 5, 1, "#555"});
  m.rects.push_back({5, 2, 10, 6, "#9ecae1", "puddle", 0.7});
  m.rects.push_back({25, 2, 30, 6, "#9ecae1", "puddle", 0.7});
  m.paths.push_back({"truck 1", "#d62728", {1, 10, 30}, {1, 4, 8}, 2.5});
  m.markers.push_back({30, 8, "#d62728", 4});
  const std::string svg = plot::render_map(m);
  EXPECT_EQ(xml_problem(svg), "");
  EXPECT_TRUE(contains(svg, ">x [m]</text>"));
  EXPECT_TRUE(contains(svg, ">y [m]</text>"));
  EXPECT_TRUE(contains(svg, "<title>puddle</title>"));
  EXPECT_TRUE(contains(svg, "fill='#d62728'>truck 1</text>"));
  const auto t = texts(svg);
  EXPECT_EQ(std::count(t.begin(), t.end(), "puddle"), 1);  // one legend entry per kind
  // Tick labels on both axes: 0 on each, 40 on x and 10 on y.
  EXPECT_GE(std::count(t.begin(), t.end(), "0"), 2);
  EXPECT_EQ(std::count(t.begin(), t.end(), "40"), 1);
  EXPECT_GE(std::count(t.begin(), t.end(), "10"), 2);
  // A metre is as long across as up: the 40 m wall is four times the 10 m one.
  static const std::regex wall(
      "<line x1='([-0-9.]+)' y1='([-0-9.]+)' x2='([-0-9.]+)' y2='([-0-9.]+)' stroke='black' stroke-width='3.0'/>");
  std::vector<double> len;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), wall); it != std::sregex_iterator(); ++it) {
    len.push_back(std::hypot(std::stod((*it)[3]) - std::stod((*it)[1]), std::stod((*it)[4]) - std::stod((*it)[2])));
  }
  ASSERT_EQ(len.size(), 2u);
  EXPECT_NEAR(len[0] / len[1], 4.0, 0.01);
  // The column keeps its radius in metres: 1 m is a tenth of the 10 m wall.
  static const std::regex disc("<circle cx='[-0-9.]+' cy='[-0-9.]+' r='([0-9.]+)' fill='#555'/>");
  std::smatch d;
  ASSERT_TRUE(std::regex_search(svg, d, disc));
  EXPECT_NEAR(std::stod(d[1]) / len[1], 0.1, 0.005);
}

TEST(PlotMap, AnEmptyMapIsStillAPicture) {
  const std::string svg = plot::render_map(plot::MapFigure{});
  EXPECT_EQ(xml_problem(svg), "");
  EXPECT_TRUE(contains(svg, ">x [m]</text>"));
  plot::MapFigure m;
  m.paths.push_back({"gone", "red", {kNaN, kInf}, {0, kNaN}});
  m.markers.push_back({kNaN, 0, "red", 4});
  const std::string nan = plot::render_map(m);
  EXPECT_EQ(xml_problem(nan), "");
  EXPECT_FALSE(contains(lower(nan), "nan"));
  EXPECT_FALSE(contains(lower(nan), "inf"));
}

TEST(PlotFile, AFailedWriteNamesTheFile) {
  const std::string bad = "/nonexistent-convoy-dir/metrics.svg";
  try {
    plot::write_file(bad, "<svg/>");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(contains(e.what(), bad)) << e.what();
  }
  const auto ok = std::filesystem::temp_directory_path() / ("convoy_plot_" + std::to_string(::getpid()) + ".svg");
  plot::write_file(ok.string(), "<svg/>\n");
  std::ifstream in(ok);
  std::string back((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(back, "<svg/>\n");
  std::filesystem::remove(ok);
}

// convoy-sim's pictures through the module: a short run on the infinity loop.
TEST(PlotSim, WriteOutputsDrawsMapAndMetricsWithTicksUnitsAndRoundedTitles) {
  sim::SimParams params;
  params.controller = config::load_controller_config(std::string(CONVOY_CONFIG_DIR) + "/controller.yaml");
  params.base.min_gap = params.controller.gains.k_min_gap;
  params.base.headway = params.controller.gains.lambda1;
  sim::Scenario sc = sim::load_scenario(std::string(CONVOY_CONFIG_DIR) + "/scenarios/infinity.yaml");
  sc.duration_s = 3.0;
  sim::RunOptions o;
  o.record = true;
  const sim::RunResult r = sim::run(sc, params, o);
  const auto dir = std::filesystem::temp_directory_path() / ("convoy_plot_sim_" + std::to_string(::getpid()));
  const auto files = sim::write_outputs(dir.string(), sc, r);
  ASSERT_EQ(files.size(), static_cast<std::size_t>(r.trucks) + 2);
  const auto read = [](const std::filesystem::path& f) {
    std::ifstream in(f);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  const std::string map = read(dir / "map.svg"), metrics = read(dir / "metrics.svg");
  std::filesystem::remove_all(dir);

  for (const std::string* svg : {&map, &metrics}) {
    EXPECT_EQ(xml_problem(*svg), "");
    EXPECT_FALSE(contains(lower(*svg), "nan"));
    const auto t = texts(*svg);
    EXPECT_GE(std::count_if(t.begin(), t.end(), is_number), 8);  // tick labels on both axes
  }
  // The map: metres on both axes, a legend of the trucks, the min gap to 3 digits.
  EXPECT_TRUE(contains(map, ">x [m]</text>"));
  EXPECT_TRUE(contains(map, ">y [m]</text>"));
  for (int i = 1; i <= r.trucks; ++i) EXPECT_TRUE(contains(map, ">truck " + std::to_string(i) + "</text>")) << i;
  std::smatch g;
  ASSERT_TRUE(std::regex_search(map, g, std::regex("min gap ([0-9.]+) m"))) << map.substr(0, 2000);
  EXPECT_EQ(g[1].str(), plot::round_for_title(r.min_gap_m));
  EXPECT_LE(g[1].str().size(), 4u);  // "2.61", not "2.61369"
  // The metrics: time in seconds, the three quantities in metres, the desired gap.
  EXPECT_TRUE(contains(metrics, ">t [s]</text>"));
  for (const char* y : {">gap [m]</text>", ">e_m1 [m]</text>", ">e_m2 [m]</text>"}) {
    EXPECT_TRUE(contains(metrics, y)) << y;
  }
  EXPECT_TRUE(contains(metrics, "desired " + plot::round_for_title(r.desired_gap) + " m"));
  EXPECT_EQ(polylines(metrics).size(), 3u * static_cast<std::size_t>(r.trucks - 1));
}
