#pragma once
/// Ground-truth relations of the Freiburg SLAM benchmark (Kümmerle et al. 2009).

#include "dpmap/Types.h"

#include <cstddef>
#include <string>
#include <vector>

namespace dpslam {

/// One line `t1 t2 x y z roll pitch yaw`: the true pose of the robot at t2 expressed in its frame
/// at t1 (metres, radians; z, roll and pitch are 0 for planar data and are not kept).
struct Relation {
  double t1_s = 0;
  double t2_s = 0;
  dpmap::Pose2 pose;     ///< x, y, yaw
  std::size_t line = 0;  ///< 1-based line number in the file
};

/// Reads a .relations file (gzip allowed). Blank lines and lines starting with '#' are skipped.
/// Throws UserError "FILE:LINE: ..." on a line without exactly 8 numeric columns, or a
/// non-finite value, and "FILE: ..." if the file cannot be read or holds no relation.
std::vector<Relation> readRelations(const std::string& path);

/// Parses relations text; `origin` names it in errors.
std::vector<Relation> parseRelations(const std::string& text, const std::string& origin);

}  // namespace dpslam
