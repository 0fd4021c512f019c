#include "app/Plot.h"

#include "app/Config.h"
#include "app/FileUtil.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/plot.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace dpslam {

NiceRange niceRange(double lo, double hi, int divisions) {
  if (!(hi > lo)) {
    const double pad = std::fabs(lo) > 0 ? std::fabs(lo) * 0.1 : 1.0;
    lo -= pad;
    hi += pad;
  }
  const double raw = (hi - lo) / divisions;
  double mag = std::pow(10.0, std::floor(std::log10(raw)));
  for (int guard = 0; guard < 8; ++guard, mag *= 10) {
    for (double f : {1.0, 2.0, 2.5, 5.0}) {
      const double step = f * mag;
      if (step < raw * (1 - 1e-12)) continue;
      const double min = std::floor(lo / step + 1e-9) * step;
      if (min + divisions * step >= hi - 1e-12 * std::fabs(hi))
        return {min, min + divisions * step, step};
    }
  }
  return {lo, hi, (hi - lo) / divisions};
}

cv::Scalar seriesColor(std::size_t i) {
  static const cv::Scalar kColors[] = {
      {40, 40, 220},   // red
      {200, 110, 20},  // blue
      {40, 160, 40},   // green
      {20, 140, 230},  // orange
      {160, 60, 160},  // purple
      {120, 120, 0},   // teal
      {60, 60, 60},    // grey
  };
  return kColors[i % (sizeof(kColors) / sizeof(kColors[0]))];
}

namespace {

std::string tickText(double v, double step) {
  // As many decimals as the step needs (0.25 -> 2, 0.5 -> 1, 20 -> 0).
  int decimals = 0;
  while (decimals < 6) {
    const double scaled = step * std::pow(10.0, decimals);
    if (std::fabs(scaled - std::round(scaled)) < 1e-6 * std::max(1.0, scaled)) break;
    ++decimals;
  }
  if (std::fabs(v) < step * 1e-9) v = 0;
  char buf[32];
  if (std::fabs(v) >= 1e6)
    std::snprintf(buf, sizeof buf, "%.3g", v);
  else
    std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

const cv::Scalar kBackground(255, 255, 255), kAxis(0, 0, 0), kGrid(215, 215, 215),
    kText(30, 30, 30);

cv::Ptr<cv::plot::Plot2d> makePlot(const std::vector<double>& x, const std::vector<double>& y,
                                   const NiceRange& rx, const NiceRange& ry, int w, int h,
                                   int divisions, cv::Scalar line) {
  cv::Mat mx(1, static_cast<int>(x.size()), CV_64F), my(1, static_cast<int>(y.size()), CV_64F);
  for (std::size_t i = 0; i < x.size(); ++i) {
    mx.at<double>(0, static_cast<int>(i)) = x[i];
    my.at<double>(0, static_cast<int>(i)) = y[i];
  }
  auto p = cv::plot::Plot2d::create(mx, my);
  p->setPlotSize(w, h);
  p->setMinX(rx.min);
  p->setMaxX(rx.max);
  p->setMinY(ry.min);
  p->setMaxY(ry.max);
  p->setPlotBackgroundColor(kBackground);
  p->setPlotAxisColor(kAxis);
  p->setPlotGridColor(kGrid);
  p->setPlotTextColor(kText);
  p->setPlotLineColor(line);
  p->setPlotLineWidth(2);
  p->setShowText(false);
  p->setShowGrid(true);
  p->setGridLinesNumber(divisions);
  p->setInvertOrientation(true);  // y grows upwards
  p->setNeedPlotLine(x.size() > 1);
  return p;
}

}  // namespace

cv::Mat renderPlot(const PlotSpec& spec) {
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  std::vector<std::vector<double>> xs, ys;
  for (const auto& s : spec.series) {
    std::vector<double> sx, sy;
    for (std::size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      sx.push_back(s.x[i]);
      sy.push_back(s.y[i]);
      x0 = std::min(x0, s.x[i]);
      x1 = std::max(x1, s.x[i]);
      y0 = std::min(y0, s.y[i]);
      y1 = std::max(y1, s.y[i]);
    }
    xs.push_back(std::move(sx));
    ys.push_back(std::move(sy));
  }
  if (!std::isfinite(x0)) throw UserError("plot '" + spec.title + "': no finite data point");
  if (spec.y_from_zero) y0 = std::min(0.0, y0);
  // Plot2d uses one number of grid divisions for both axes: take the one (around the asked
  // number) that wastes the least of the plot on empty range.
  int divisions = spec.grid_lines;
  double best = std::numeric_limits<double>::infinity();
  const double ylo = y0, yhi = y1 > y0 ? y1 : y0 + 1;
  for (int dv = std::max(2, spec.grid_lines - 2); dv <= spec.grid_lines + 1; ++dv) {
    const NiceRange a = niceRange(x0, x1, dv), b = niceRange(ylo, yhi, dv);
    const double waste = (a.max - a.min) / std::max(1e-300, x1 - x0 > 0 ? x1 - x0 : a.max - a.min) +
                         (b.max - b.min) / (yhi - ylo);
    if (waste < best - 1e-9) {
      best = waste;
      divisions = dv;
    }
  }
  const NiceRange rx = niceRange(x0, x1, divisions);
  const NiceRange ry = niceRange(ylo, yhi, divisions);

  const int left = 70, right = 20, top = 36, bottom = 56;
  const int pw = std::max(100, spec.width - left - right);
  const int ph = std::max(80, spec.height - top - bottom);
  cv::Mat plot;
  // Plot2d renders the grid and axes; every series is drawn over the same grid, and only the
  // pixels its line changed (against a rendering with an invisible line) are kept.
  bool have_base = false;
  for (std::size_t k = 0; k < xs.size(); ++k) {
    if (xs[k].empty()) continue;
    cv::Mat with_line, without_line;
    makePlot(xs[k], ys[k], rx, ry, pw, ph, divisions, spec.series[k].color)->render(with_line);
    makePlot(xs[k], ys[k], rx, ry, pw, ph, divisions, kBackground)->render(without_line);
    if (!have_base) {
      plot = without_line.clone();
      have_base = true;
    }
    cv::Mat diff, mask;
    cv::absdiff(with_line, without_line, diff);
    cv::cvtColor(diff, mask, cv::COLOR_BGR2GRAY);
    mask = mask > 0;
    with_line.copyTo(plot, mask);
    if (xs[k].size() <= 20)  // few points (a sweep): mark each, Plot2d only joins them
      for (std::size_t i = 0; i < xs[k].size(); ++i) {
        const double u = (xs[k][i] - rx.min) / (rx.max - rx.min) * (pw - 1);
        const double v = (1 - (ys[k][i] - ry.min) / (ry.max - ry.min)) * (ph - 1);
        cv::circle(plot,
                   cv::Point(static_cast<int>(std::lround(u)), static_cast<int>(std::lround(v))), 4,
                   spec.series[k].color, cv::FILLED, cv::LINE_AA);
      }
  }

  cv::Mat img(spec.height, spec.width, CV_8UC3, kBackground);
  plot.copyTo(img(cv::Rect(left, top, pw, ph)));
  cv::rectangle(img, cv::Rect(left - 1, top - 1, pw + 2, ph + 2), kAxis, 1);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const double fs = 0.42;
  // Values of Plot2d's grid lines: it divides each range into grid_lines equal parts.
  for (int i = 0; i <= divisions; ++i) {
    const double fx = static_cast<double>(i) / divisions;
    const std::string tx = tickText(rx.min + i * rx.step, rx.step);
    int base = 0;
    const cv::Size sz = cv::getTextSize(tx, font, fs, 1, &base);
    cv::putText(img, tx, cv::Point(left + static_cast<int>(fx * pw) - sz.width / 2, top + ph + 16),
                font, fs, kText, 1, cv::LINE_AA);
    const std::string ty = tickText(ry.min + i * ry.step, ry.step);
    const cv::Size szy = cv::getTextSize(ty, font, fs, 1, &base);
    cv::putText(
        img, ty,
        cv::Point(left - 6 - szy.width, top + ph - static_cast<int>(fx * ph) + szy.height / 2),
        font, fs, kText, 1, cv::LINE_AA);
  }
  {
    int base = 0;
    const cv::Size sz = cv::getTextSize(spec.x_label, font, 0.5, 1, &base);
    cv::putText(img, spec.x_label, cv::Point(left + pw / 2 - sz.width / 2, spec.height - 12), font,
                0.5, kText, 1, cv::LINE_AA);
    cv::putText(img, spec.title, cv::Point(left, 22), font, 0.55, kText, 1, cv::LINE_AA);
    // The y title, rotated: drawn horizontally and turned by 90 degrees.
    const cv::Size szy = cv::getTextSize(spec.y_label, font, 0.5, 1, &base);
    cv::Mat label(szy.height + base + 4, szy.width + 4, CV_8UC3, kBackground);
    cv::putText(label, spec.y_label, cv::Point(2, szy.height + 1), font, 0.5, kText, 1,
                cv::LINE_AA);
    cv::rotate(label, label, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int ly = std::max(0, top + ph / 2 - label.rows / 2);
    if (label.rows <= spec.height - ly && label.cols < left)
      label.copyTo(img(cv::Rect(2, ly, label.cols, label.rows)));
  }
  // Legend, top right inside the plot.
  int ly = top + 16;
  for (std::size_t k = 0; k < spec.series.size(); ++k) {
    if (spec.series[k].label.empty() || xs[k].empty()) continue;  // nothing drawn: no entry
    int base = 0;
    const cv::Size sz = cv::getTextSize(spec.series[k].label, font, fs, 1, &base);
    const int lx = left + pw - sz.width - 36;
    cv::rectangle(img, cv::Rect(lx - 4, ly - sz.height - 4, sz.width + 36, sz.height + 9),
                  kBackground, cv::FILLED);
    cv::line(img, cv::Point(lx, ly - sz.height / 2), cv::Point(lx + 22, ly - sz.height / 2),
             spec.series[k].color, 2, cv::LINE_AA);
    cv::putText(img, spec.series[k].label, cv::Point(lx + 28, ly), font, fs, kText, 1, cv::LINE_AA);
    ly += sz.height + 10;
  }
  return img;
}

void writePlotPng(const std::string& path, const PlotSpec& spec) {
  const cv::Mat img = renderPlot(spec);
  std::vector<uchar> buf;
  if (!cv::imencode(".png", img, buf)) throw UserError(path + ": cannot encode PNG");
  writeFileAtomic(path, std::string(buf.begin(), buf.end()));
}

}  // namespace dpslam
