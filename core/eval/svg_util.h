// Small helpers shared by the SVG writers (svg_histogram.h, svg_line_chart.h).
#ifndef FUZZYGEO_CORE_EVAL_SVG_UTIL_H_
#define FUZZYGEO_CORE_EVAL_SVG_UTIL_H_

#include <string>

#include "absl/strings/str_format.h"

namespace fuzzygeo::svg_internal {

// Text content or attribute value with <, >, & and " escaped.
inline std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// The opening of a white width x height document with a centred title (close with "</svg>\n").
inline std::string Open(double width, double height, const std::string& title) {
  return absl::StrFormat(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
      "font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%%\" height=\"100%%\" "
      "fill=\"white\"/>\n<text x=\"%.0f\" y=\"20\" text-anchor=\"middle\" font-size=\"14\">%s"
      "</text>\n",
      width, height, width / 2, Escape(title));
}

}  // namespace fuzzygeo::svg_internal

#endif  // FUZZYGEO_CORE_EVAL_SVG_UTIL_H_
