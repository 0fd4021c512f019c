#include "app/EvalIO.h"

#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/Json.h"
#include "app/NumberLines.h"
#include "app/StderrCapture.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <optional>

namespace dpslam {

namespace {

std::size_t columnsOf(TrajectoryFormat f) {
  switch (f) {
    case TrajectoryFormat::Tum:
      return 8;
    case TrajectoryFormat::MrptPose2d:
      return 4;
    case TrajectoryFormat::MrptPose3d:
      return 7;
  }
  return 0;
}

const char* columnNames(TrajectoryFormat f) {
  switch (f) {
    case TrajectoryFormat::Tum:
      return "t x y z qx qy qz qw";
    case TrajectoryFormat::MrptPose2d:
      return "t x y phi";
    case TrajectoryFormat::MrptPose3d:
      return "t x y z yaw pitch roll";
  }
  return "";
}

/// The format of a file whose first data line has `columns` columns, or UserError.
TrajectoryFormat formatOfColumns(std::size_t columns, const std::string& where) {
  for (const auto f :
       {TrajectoryFormat::Tum, TrajectoryFormat::MrptPose2d, TrajectoryFormat::MrptPose3d})
    if (columnsOf(f) == columns) return f;
  std::string hint;
  if (columns == 6)
    hint = "; MRPT's 'x y z yaw pitch roll' path files have no timestamps to match poses by";
  throw UserError(where + std::to_string(columns) +
                  " columns: not a trajectory format (8 columns TUM 't x y z qx qy qz qw', 4 "
                  "columns MRPT 't x y phi', 7 columns MRPT 't x y z yaw pitch roll')" +
                  hint);
}

/// The poses of `text`; `forced` fixes the format (else the first data line's columns tell it).
TrajectoryFile parsePoses(const std::string& text, const std::string& origin,
                          std::optional<TrajectoryFormat> forced) {
  TrajectoryFile file;
  std::optional<TrajectoryFormat> format = forced;
  std::vector<StampedPose>& out = file.poses;
  forEachLine(text, [&](const std::string& line, std::size_t n) {
    if (!format) {
      const std::size_t columns = countColumns(line);
      if (columns == 0) return;
      format = formatOfColumns(columns, lineWhere(origin, n));
    }
    const auto v = parseNumberLine(line, origin, n, columnsOf(*format), columnNames(*format));
    if (v.empty()) return;
    StampedPose p;
    p.t_s = v[0];
    p.pose.x_m = v[1];
    p.pose.y_m = v[2];
    if (*format == TrajectoryFormat::Tum) {
      const double qx = v[4], qy = v[5], qz = v[6], qw = v[7];
      // hypot: the squares of a component beyond 1e154 overflow to inf ("|q| = null").
      const double norm = std::hypot(std::hypot(qx, qy), std::hypot(qz, qw));
      // A non-unit quaternion usually means the columns are not in TUM order.
      if (!(std::abs(norm - 1.0) <= 1e-3))
        throw UserError(lineWhere(origin, n) +
                        "quaternion is not of unit length (|q| = " + Json::number(norm) + ")");
      // Yaw of the quaternion (atan2 makes it insensitive to the small deviation from unit
      // length).
      p.pose.theta_rad =
          std::atan2(2.0 * (qw * qz + qx * qy), qw * qw + qx * qx - qy * qy - qz * qz);
    } else {
      const double yaw = *format == TrajectoryFormat::MrptPose2d ? v[3] : v[4];
      p.pose.theta_rad = std::atan2(std::sin(yaw), std::cos(yaw));  // into (-pi, pi]
    }
    // Farther than a million kilometres is no robot's path, and the squares of such
    // coordinates overflow the error statistics (an ATE of "n/a").
    constexpr double kMaxCoordinateM = 1e9;
    for (int c = 1; c <= 3; ++c) {
      if (c == 3 && *format == TrajectoryFormat::MrptPose2d) break;  // column 4 is phi
      if (!(std::abs(v[c]) <= kMaxCoordinateM))
        throw UserError(lineWhere(origin, n) + "column " + std::to_string(c + 1) + " is " +
                        Json::number(v[c]) + " m, beyond the 1e9 m a trajectory may reach");
    }
    if (!out.empty() && !(v[0] > out.back().t_s))
      throw UserError(lineWhere(origin, n) + "timestamp " + Json::number(v[0]) +
                      " is not after the previous one (timestamps must increase)");
    out.push_back(p);
  });
  if (out.empty()) {
    if (forced) throw UserError(origin + ": no poses (expected lines 't x y z qx qy qz qw')");
    throw UserError(origin +
                    ": no poses (expected lines 't x y z qx qy qz qw' (TUM) or 't x y phi' "
                    "(MRPT))");
  }
  file.format = *format;
  return file;
}

}  // namespace

const char* describeTrajectoryFormat(TrajectoryFormat format) {
  switch (format) {
    case TrajectoryFormat::Tum:
      return "TUM 't x y z qx qy qz qw'";
    case TrajectoryFormat::MrptPose2d:
      return "MRPT 't x y phi'";
    case TrajectoryFormat::MrptPose3d:
      return "MRPT 't x y z yaw pitch roll'";
  }
  return "unknown";
}

TrajectoryFile parseTrajectoryFile(const std::string& text, const std::string& origin) {
  return parsePoses(text, origin, std::nullopt);
}

TrajectoryFile readTrajectoryFile(const std::string& path) {
  return parsePoses(readTextFileMaybeGz(path), path, std::nullopt);
}

std::vector<StampedPose> parseTumTrajectory(const std::string& text, const std::string& origin) {
  return parsePoses(text, origin, TrajectoryFormat::Tum).poses;
}

std::vector<StampedPose> readTumTrajectory(const std::string& path) {
  return parseTumTrajectory(readTextFileMaybeGz(path), path);
}

OccupancyImage readOccupancyPng(const std::string& path, double resolution_m, double origin_x_m,
                                double origin_y_m) {
  // readFileMaybeGz gives a clear "no such file" error; imdecode then reads the bytes.
  const std::string bytes = readFileMaybeGz(path);
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  cv::Mat gray;
  std::string decoder_says;
  {
    // libpng prints its own "libpng error: ..." and OpenCV a warning: keep them for our line.
    StderrCapture quiet;
    try {
      gray = cv::imdecode(raw, cv::IMREAD_GRAYSCALE);
    } catch (const cv::Exception& e) {
      gray.release();
      decoder_says = e.msg;
    }
    if (decoder_says.empty()) decoder_says = quiet.text();
  }
  if (gray.empty()) {
    const std::string why = firstLine(decoder_says);
    throw UserError(path + ": not a readable image" + (why.empty() ? "" : " (" + why + ")"));
  }
  if (gray.depth() != CV_8U) gray.convertTo(gray, CV_8U);
  OccupancyImage img;
  img.width = gray.cols;
  img.height = gray.rows;
  img.resolution_m = resolution_m;
  img.origin_x_m = origin_x_m;
  img.origin_y_m = origin_y_m;
  img.cells.resize(static_cast<std::size_t>(img.width) * static_cast<std::size_t>(img.height));
  for (int r = 0; r < gray.rows; ++r) {
    const uint8_t* row = gray.ptr<uint8_t>(r);
    for (int c = 0; c < gray.cols; ++c)
      img.cells[static_cast<std::size_t>(r) * static_cast<std::size_t>(img.width) +
                static_cast<std::size_t>(c)] = classifyGray(row[c]);
  }
  return img;
}

}  // namespace dpslam
