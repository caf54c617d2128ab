#include "core/eval/svg_line_chart.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/eval/svg_util.h"

namespace fuzzygeo {
namespace {

using svg_internal::Escape;

// Maps data values to [0, 1] on a linear or log axis.
struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  bool Usable(double v) const { return std::isfinite(v) && (!log || v > 0); }
  double T(double v) const { return log ? std::log10(v) : v; }
  double Unit(double v) const { return (T(v) - T(lo)) / std::max(1e-300, T(hi) - T(lo)); }
  std::vector<double> Ticks() const {
    std::vector<double> t;
    if (log) {
      for (double d = std::floor(std::log10(lo)); d <= std::ceil(std::log10(hi)); d += 1) {
        for (double m : {1.0, 2.0, 5.0}) {
          const double v = m * std::pow(10.0, d);
          if (v >= lo * 0.999 && v <= hi * 1.001) t.push_back(v);
        }
      }
    } else {
      for (int i = 0; i <= 4; ++i) t.push_back(lo + (hi - lo) * i / 4);
    }
    return t;
  }
};

}  // namespace

std::string RenderLineChartsSvg(const std::string& title, const std::vector<LineChart>& charts) {
  constexpr double kW = 420, kH = 320, kLeft = 56, kRight = 16, kTop = 48, kBottom = 70;
  // Legend rows (two entries a row, unlabelled series left out) below each chart.
  size_t legend_rows = 0;
  for (const LineChart& chart : charts) {
    size_t labelled = 0;
    for (const LineSeries& s : chart.series) labelled += !s.label.empty();
    legend_rows = std::max(legend_rows, (labelled + 1) / 2);
  }
  const double width = kW * std::max<size_t>(1, charts.size()) + 20;
  const double height = kH + kTop + 13.0 * std::max<double>(0, legend_rows - 2.0);
  std::string svg = svg_internal::Open(width, height, title);
  for (size_t c = 0; c < charts.size(); ++c) {
    const LineChart& chart = charts[c];
    Axis ax{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
            chart.log_x};
    Axis ay{ax.lo, ax.hi, chart.log_y};
    for (const LineSeries& s : chart.series) {
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!ax.Usable(s.x[i]) || !ay.Usable(s.y[i])) continue;
        ax.lo = std::min(ax.lo, s.x[i]);
        ax.hi = std::max(ax.hi, s.x[i]);
        ay.lo = std::min(ay.lo, s.y[i]);
        ay.hi = std::max(ay.hi, s.y[i]);
      }
    }
    if (chart.y_min < chart.y_max) ay.lo = chart.y_min, ay.hi = chart.y_max;
    if (!(ax.lo < ax.hi)) ax.lo = ax.log ? 0.1 : 0, ax.hi = 1;
    if (!(ay.lo < ay.hi)) ay.hi = ay.lo + 1;
    const double x0 = 10 + c * kW + kLeft, y0 = kTop + kH - kBottom;
    const double pw = kW - kLeft - kRight, ph = kH - kBottom - 20;
    auto px = [&](double v) { return x0 + pw * ax.Unit(v); };
    auto py = [&](double v) { return y0 - ph * ay.Unit(v); };
    absl::StrAppendFormat(&svg, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n",
                          x0 + pw / 2, kTop - 8.0, Escape(chart.title));
    absl::StrAppendFormat(&svg,
                          "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" "
                          "fill=\"none\" stroke=\"black\"/>\n",
                          x0, y0 - ph, pw, ph);
    for (double t : ax.Ticks()) {
      absl::StrAppendFormat(&svg,
                            "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                            "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%.3g</text>\n",
                            px(t), y0, px(t), y0 - ph, px(t), y0 + 14, t);
    }
    for (double t : ay.Ticks()) {
      absl::StrAppendFormat(&svg,
                            "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>"
                            "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%.3g</text>\n",
                            x0, py(t), x0 + pw, py(t), x0 - 4, py(t) + 4, t);
    }
    absl::StrAppendFormat(&svg, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n",
                          x0 + pw / 2, y0 + 30, Escape(chart.x_label));
    absl::StrAppendFormat(&svg,
                          "<text transform=\"translate(%.1f,%.1f) rotate(-90)\" "
                          "text-anchor=\"middle\">%s</text>\n",
                          x0 - 42, y0 - ph / 2, Escape(chart.y_label));
    size_t legend = 0;
    for (size_t si = 0; si < chart.series.size(); ++si) {
      const LineSeries& s = chart.series[si];
      std::string points;
      for (size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
        if (!ax.Usable(s.x[i]) || !ay.Usable(s.y[i])) continue;
        const double y = std::clamp(s.y[i], ay.lo, ay.hi);
        absl::StrAppendFormat(&points, "%.1f,%.1f ", px(s.x[i]), py(y));
        if (!s.dashed) {
          absl::StrAppendFormat(&svg, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"2.5\" fill=\"%s\"/>\n",
                                px(s.x[i]), py(y), s.color);
        }
      }
      absl::StrAppendFormat(&svg,
                            "<polyline points=\"%s\" fill=\"none\" stroke=\"%s\" "
                            "stroke-width=\"1.5\"%s/>\n",
                            points, s.color, s.dashed ? " stroke-dasharray=\"5,3\"" : "");
      if (s.label.empty()) continue;
      // Legend below the axis label, two columns.
      const double lx = x0 + (legend % 2) * pw / 2, ly = y0 + 46 + 13.0 * (legend / 2);
      ++legend;
      absl::StrAppendFormat(&svg,
                            "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
                            "stroke-width=\"2\"%s/><text x=\"%.1f\" y=\"%.1f\">%s</text>\n",
                            lx, ly - 4, lx + 16, ly - 4, s.color,
                            s.dashed ? " stroke-dasharray=\"5,3\"" : "", lx + 20, ly,
                            Escape(s.label));
    }
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace fuzzygeo
