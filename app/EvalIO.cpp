#include "app/EvalIO.h"

#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/Json.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace dpslam {

std::vector<double> parseNumberLine(const std::string& line, const std::string& origin,
                                    std::size_t line_no, std::size_t columns, const char* what) {
  const auto where = [&] { return origin + ":" + std::to_string(line_no) + ": "; };
  std::vector<std::string> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    if (i >= line.size()) break;
    const std::size_t b = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    tokens.push_back(line.substr(b, i - b));
  }
  if (tokens.empty() || tokens[0][0] == '#') return {};
  if (tokens.size() != columns)
    throw UserError(where() + "expected " + std::to_string(columns) + " columns (" + what +
                    "), got " + std::to_string(tokens.size()));
  std::vector<double> values;
  values.reserve(columns);
  for (std::size_t c = 0; c < tokens.size(); ++c) {
    const char* s = tokens[c].c_str();
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(s, &end);
    // A token with a NUL byte inside: strtod stops there, the rest must not be ignored.
    if (end == s || end != s + tokens[c].size())
      throw UserError(where() + "column " + std::to_string(c + 1) + " '" + tokens[c] +
                      "' is not a number");
    if (!std::isfinite(v) || errno == ERANGE)
      throw UserError(where() + "column " + std::to_string(c + 1) + " '" + tokens[c] +
                      "' is not a finite number");
    values.push_back(v);
  }
  return values;
}

std::vector<StampedPose> parseTumTrajectory(const std::string& text, const std::string& origin) {
  std::vector<StampedPose> out;
  forEachLine(text, [&](const std::string& line, std::size_t n) {
    const auto v = parseNumberLine(line, origin, n, 8, "t x y z qx qy qz qw");
    if (v.empty()) return;
    const double qx = v[4], qy = v[5], qz = v[6], qw = v[7];
    const double norm = std::sqrt(qx * qx + qy * qy + qz * qz + qw * qw);
    // A non-unit quaternion usually means the columns are not in TUM order (t x y z qx qy qz qw).
    if (!(std::abs(norm - 1.0) <= 1e-3))
      throw UserError(origin + ":" + std::to_string(n) +
                      ": quaternion is not of unit length (|q| = " + Json::number(norm) + ")");
    // Farther than a million kilometres is no robot's path, and the squares of such
    // coordinates overflow the error statistics (an ATE of "n/a").
    constexpr double kMaxCoordinateM = 1e9;
    for (int c = 1; c <= 3; ++c)
      if (!(std::abs(v[c]) <= kMaxCoordinateM))
        throw UserError(origin + ":" + std::to_string(n) + ": column " + std::to_string(c + 1) +
                        " is " + Json::number(v[c]) +
                        " m, beyond the 1e9 m a trajectory may reach");
    if (!out.empty() && !(v[0] > out.back().t_s))
      throw UserError(origin + ":" + std::to_string(n) + ": timestamp " + Json::number(v[0]) +
                      " is not after the previous one (timestamps must increase)");
    StampedPose p;
    p.t_s = v[0];
    p.pose.x_m = v[1];
    p.pose.y_m = v[2];
    // Yaw of the quaternion (atan2 makes it insensitive to the small deviation from unit length).
    p.pose.theta_rad = std::atan2(2.0 * (qw * qz + qx * qy), qw * qw + qx * qx - qy * qy - qz * qz);
    out.push_back(p);
  });
  if (out.empty()) throw UserError(origin + ": no poses (expected lines 't x y z qx qy qz qw')");
  return out;
}

std::vector<StampedPose> readTumTrajectory(const std::string& path) {
  return parseTumTrajectory(readTextFileMaybeGz(path), path);
}

OccupancyImage readOccupancyPng(const std::string& path, double resolution_m, double origin_x_m,
                                double origin_y_m) {
  // readFileMaybeGz gives a clear "no such file" error; imdecode then reads the bytes.
  const std::string bytes = readFileMaybeGz(path);
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
  cv::Mat gray = cv::imdecode(raw, cv::IMREAD_GRAYSCALE);
  if (gray.empty()) throw UserError(path + ": not a readable image");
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
