#pragma once
/// Line plots for the reports, drawn by OpenCV's plot module (cv::plot::Plot2d, from Debian's
/// libopencv-contrib-dev): it draws the data, the grid and the axes. Plot2d draws one series
/// and writes no tick values, so this wrapper (a) renders every series with the same ranges
/// and keeps of each rendering only the pixels its line changed, and (b) writes the values of
/// Plot2d's grid lines, the axis titles and a legend in a margin with cv::putText.

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace dpslam {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;     ///< same length; non-finite points are left out
  cv::Scalar color{0, 0, 255};  ///< BGR
};

struct PlotSpec {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  int width = 760, height = 420;  ///< whole image, margins included
  bool y_from_zero = true;        ///< errors, times: the y axis starts at 0
  int grid_lines = 5;             ///< Plot2d's grid divisions (ticks)
};

/// Axis range covering [lo, hi] in `divisions` steps of a "nice" size (1, 2, 2.5 or 5 × 10^k).
struct NiceRange {
  double min = 0, max = 1, step = 0.2;
};
NiceRange niceRange(double lo, double hi, int divisions);

/// The rendered plot (BGR, 8-bit). Throws UserError if no series has a finite point.
cv::Mat renderPlot(const PlotSpec& spec);

/// renderPlot, written as PNG atomically.
void writePlotPng(const std::string& path, const PlotSpec& spec);

/// Distinct colours for series i = 0, 1, ... (BGR).
cv::Scalar seriesColor(std::size_t i);

}  // namespace dpslam
