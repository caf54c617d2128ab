// Figure-5-style histograms written as standalone SVG (no plotting dependency): one panel per
// statistic, bars of several series (e.g. ICD green, GDD red) side by side per bin.
#ifndef FUZZYGEO_CORE_EVAL_SVG_HISTOGRAM_H_
#define FUZZYGEO_CORE_EVAL_SVG_HISTOGRAM_H_

#include <string>
#include <vector>

namespace fuzzygeo {

struct HistogramSeries {
  std::string label;        // legend, e.g. "ICD"
  std::string color;        // CSS colour
  std::vector<double> values;  // one per bin (e.g. fraction of pairs)
};

struct HistogramPanel {
  std::string title;                   // e.g. "(1) first correct permutation"
  std::vector<std::string> bin_labels;  // x axis
  std::vector<HistogramSeries> series;
  std::string y_label = "fraction of pairs";
};

// Panels side by side, one shared title.
std::string RenderHistogramSvg(const std::string& title, const std::vector<HistogramPanel>& panels);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_SVG_HISTOGRAM_H_
