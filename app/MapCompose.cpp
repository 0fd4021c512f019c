#include "app/MapCompose.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace dpslam {

namespace {

struct Box {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  void add(double x, double y) {
    x0 = std::min(x0, x);
    y0 = std::min(y0, y);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
  }
  bool valid() const { return x1 >= x0 && y1 >= y0; }
};

// The world box of the cells of `m` that are not unknown.
void addKnown(Box& b, const OccupancyImage& m) {
  for (int r = 0; r < m.height; ++r)
    for (int c = 0; c < m.width; ++c)
      if (m.at(c, r) != CellState::Unknown) {
        const double x = m.origin_x_m + c * m.resolution_m;
        const double y = m.origin_y_m + (m.height - r - 1) * m.resolution_m;
        b.add(x, y);
        b.add(x + m.resolution_m, y + m.resolution_m);
      }
}

CellState stateAt(const OccupancyImage& m, double x, double y) {
  const int c = static_cast<int>(std::floor((x - m.origin_x_m) / m.resolution_m));
  const int rb = static_cast<int>(std::floor((y - m.origin_y_m) / m.resolution_m));
  return m.at(c, m.height - 1 - rb);
}

}  // namespace

cv::Mat composeMaps(const std::vector<MapPanel>& panels, const OccupancyImage* gt_map,
                    const std::vector<dpmap::Pose2>& gt_path,
                    const std::optional<dpmap::Pose2>& gt_final, int max_side_px) {
  Box box;
  double res = std::numeric_limits<double>::infinity();
  if (gt_map) {
    box.add(gt_map->origin_x_m, gt_map->origin_y_m);
    box.add(gt_map->origin_x_m + gt_map->width * gt_map->resolution_m,
            gt_map->origin_y_m + gt_map->height * gt_map->resolution_m);
    res = std::min(res, gt_map->resolution_m);
  }
  for (const auto& p : panels) {
    addKnown(box, p.map);
    res = std::min(res, p.map.resolution_m);
    for (const auto& q : p.path) box.add(q.x_m, q.y_m);
  }
  for (const auto& q : gt_path) box.add(q.x_m, q.y_m);
  if (gt_final) box.add(gt_final->x_m, gt_final->y_m);
  if (!box.valid()) box = Box{}, box.add(-1, -1), box.add(1, 1);
  const double margin = 0.03 * std::max(box.x1 - box.x0, box.y1 - box.y0) + 0.1;
  box.x0 -= margin, box.y0 -= margin, box.x1 += margin, box.y1 += margin;
  if (!std::isfinite(res) || res <= 0) res = 0.05;
  res = std::max(res, std::max(box.x1 - box.x0, box.y1 - box.y0) / max_side_px);
  const int w = std::max(1, static_cast<int>(std::ceil((box.x1 - box.x0) / res)));
  const int h = std::max(1, static_cast<int>(std::ceil((box.y1 - box.y0) / res)));
  const int title_h = 28, gap = 12;
  cv::Mat out(h + title_h, static_cast<int>(panels.size()) * (w + gap) - gap + 0, CV_8UC3,
              cv::Scalar(255, 255, 255));
  const auto toPx = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround((x - box.x0) / res)),
                     static_cast<int>(std::lround((box.y1 - y) / res)));
  };
  for (std::size_t k = 0; k < panels.size(); ++k) {
    const MapPanel& p = panels[k];
    cv::Mat img(h, w, CV_8UC3);
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) {
        const double x = box.x0 + (c + 0.5) * res, y = box.y1 - (r + 0.5) * res;
        const CellState s = stateAt(p.map, x, y);
        cv::Vec3b v = s == CellState::Occupied ? cv::Vec3b(0, 0, 0)
                      : s == CellState::Free   ? cv::Vec3b(255, 255, 255)
                                               : cv::Vec3b(205, 205, 205);
        if (gt_map && stateAt(*gt_map, x, y) == CellState::Occupied)
          v = cv::Vec3b(static_cast<uchar>((v[0] + 255) / 2), static_cast<uchar>((v[1] + 120) / 2),
                        static_cast<uchar>(v[2] / 2));
        img.at<cv::Vec3b>(r, c) = v;
      }
    const auto drawPath = [&](const std::vector<dpmap::Pose2>& path, cv::Scalar color) {
      std::vector<cv::Point> pts;
      for (const auto& q : path) pts.push_back(toPx(q.x_m, q.y_m));
      if (pts.size() > 1) cv::polylines(img, pts, false, color, 1, cv::LINE_AA);
      if (!pts.empty()) cv::circle(img, pts.front(), 3, color, cv::FILLED, cv::LINE_AA);
    };
    drawPath(gt_path, cv::Scalar(40, 160, 40));
    drawPath(p.path, p.color);
    if (gt_final)
      cv::drawMarker(img, toPx(gt_final->x_m, gt_final->y_m), cv::Scalar(40, 160, 40),
                     cv::MARKER_CROSS, 14, 2);
    const int x_off = static_cast<int>(k) * (w + gap);
    img.copyTo(out(cv::Rect(x_off, title_h, w, h)));
    cv::putText(out, p.title, cv::Point(x_off + 4, 19), cv::FONT_HERSHEY_SIMPLEX, 0.55,
                cv::Scalar(30, 30, 30), 1, cv::LINE_AA);
  }
  return out;
}

}  // namespace dpslam
