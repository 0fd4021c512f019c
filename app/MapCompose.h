#pragma once
/// Pictures of estimated maps side by side over the ground truth, in one world frame.

#include "app/EvalMetrics.h"

#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

namespace dpslam {

struct MapPanel {
  std::string title;
  OccupancyImage map;              ///< the method's map (classified PNG, placed in the world)
  std::vector<dpmap::Pose2> path;  ///< its trajectory
  cv::Scalar color{40, 40, 220};   ///< BGR of the path
};

/// One image with a panel per method, all at the same scale over the same world window: the
/// union of the ground-truth map, the known cells of every map and every path. Cells: free
/// white, unknown light grey, occupied black; ground-truth walls blended in blue; the
/// ground-truth path green; the reference final pose a green cross. `max_side_px` bounds
/// each panel.
cv::Mat composeMaps(const std::vector<MapPanel>& panels, const OccupancyImage* gt_map,
                    const std::vector<dpmap::Pose2>& gt_path,
                    const std::optional<dpmap::Pose2>& gt_final, int max_side_px = 560);

}  // namespace dpslam
