// Line charts written as standalone SVG (no plotting dependency), for curves such as accuracy
// against sigma or ||G - G'||_inf against sigma with its bound: one panel per chart, one
// polyline with markers per series, optional logarithmic axes.
#ifndef FUZZYGEO_CORE_EVAL_SVG_LINE_CHART_H_
#define FUZZYGEO_CORE_EVAL_SVG_LINE_CHART_H_

#include <string>
#include <vector>

namespace fuzzygeo {

struct LineSeries {
  std::string label;      // legend
  std::string color;      // CSS colour
  std::vector<double> x;  // same length as y; non-finite points are skipped
  std::vector<double> y;
  bool dashed = false;    // e.g. a bound next to the measured curve
};

struct LineChart {
  std::string title;
  std::string x_label, y_label;
  std::vector<LineSeries> series;
  bool log_x = false, log_y = false;  // log axes need positive values (others are skipped)
  // Fixed y range when y_min < y_max; otherwise the range of the data.
  double y_min = 0, y_max = 0;
};

// Charts side by side under one title.
std::string RenderLineChartsSvg(const std::string& title, const std::vector<LineChart>& charts);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_SVG_LINE_CHART_H_
