#include "core/eval/svg_histogram.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/eval/svg_util.h"

namespace fuzzygeo {
namespace {

using svg_internal::Escape;

}  // namespace

std::string RenderHistogramSvg(const std::string& title, const std::vector<HistogramPanel>& panels) {
  constexpr double kPanelW = 360, kPanelH = 260, kLeft = 46, kBottom = 60, kTop = 40;
  const double width = kPanelW * std::max<size_t>(1, panels.size()) + 20;
  const double height = kPanelH + kTop + 30;
  std::string svg = svg_internal::Open(width, height, title);
  for (size_t p = 0; p < panels.size(); ++p) {
    const HistogramPanel& panel = panels[p];
    const double x0 = 10 + p * kPanelW + kLeft, y0 = kTop + kPanelH - kBottom;
    const double plot_w = kPanelW - kLeft - 20, plot_h = kPanelH - kBottom - 10;
    double vmax = 0;
    for (const auto& s : panel.series) {
      for (double v : s.values) vmax = std::max(vmax, v);
    }
    vmax = vmax > 0 ? vmax : 1;
    absl::StrAppendFormat(&svg, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%s</text>\n",
                          x0 + plot_w / 2, kTop - 6.0, Escape(panel.title));
    absl::StrAppendFormat(&svg,
                          "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"black\"/>\n"
                          "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"black\"/>\n",
                          x0, y0, x0 + plot_w, y0, x0, y0, x0, y0 - plot_h);
    for (int t = 0; t <= 4; ++t) {
      const double v = vmax * t / 4, y = y0 - plot_h * t / 4;
      absl::StrAppendFormat(&svg,
                            "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%.2g</text>"
                            "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"#ddd\"/>\n",
                            x0 - 4, y + 4, v, x0, y, x0 + plot_w, y);
    }
    const size_t bins = panel.bin_labels.size();
    const double bin_w = bins ? plot_w / bins : plot_w;
    const size_t ns = std::max<size_t>(1, panel.series.size());
    for (size_t b = 0; b < bins; ++b) {
      for (size_t s = 0; s < panel.series.size(); ++s) {
        const double v = b < panel.series[s].values.size() ? panel.series[s].values[b] : 0;
        const double bw = bin_w * 0.8 / ns;
        const double bx = x0 + b * bin_w + bin_w * 0.1 + s * bw;
        const double bh = plot_h * v / vmax;
        absl::StrAppendFormat(&svg,
                              "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" "
                              "fill=\"%s\"><title>%s %s: %.3g</title></rect>\n",
                              bx, y0 - bh, bw, bh, Escape(panel.series[s].color),
                              Escape(panel.series[s].label), Escape(panel.bin_labels[b]), v);
      }
      absl::StrAppendFormat(&svg,
                            "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\" "
                            "transform=\"rotate(-45 %.1f %.1f)\">%s</text>\n",
                            x0 + (b + 0.5) * bin_w, y0 + 14, x0 + (b + 0.5) * bin_w, y0 + 14,
                            Escape(panel.bin_labels[b]));
    }
    for (size_t s = 0; s < panel.series.size(); ++s) {
      absl::StrAppendFormat(&svg,
                            "<rect x=\"%.1f\" y=\"%.1f\" width=\"10\" height=\"10\" fill=\"%s\"/>"
                            "<text x=\"%.1f\" y=\"%.1f\">%s</text>\n",
                            x0 + plot_w - 70, y0 - plot_h + 4 + 14.0 * s,
                            Escape(panel.series[s].color), x0 + plot_w - 56,
                            y0 - plot_h + 13 + 14.0 * s, Escape(panel.series[s].label));
    }
    absl::StrAppendFormat(&svg,
                          "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\" "
                          "transform=\"rotate(-90 %.1f %.1f)\">%s</text>\n",
                          x0 - 34, y0 - plot_h / 2, x0 - 34, y0 - plot_h / 2,
                          Escape(panel.y_label));
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace fuzzygeo
