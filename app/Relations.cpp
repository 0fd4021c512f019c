#include "app/Relations.h"

#include "app/Config.h"
#include "app/FileUtil.h"
#include "app/NumberLines.h"

namespace dpslam {

std::vector<Relation> parseRelations(const std::string& text, const std::string& origin) {
  std::vector<Relation> out;
  forEachLine(text, [&](const std::string& line, std::size_t n) {
    const auto v = parseNumberLine(line, origin, n, 8, "t1 t2 x y z roll pitch yaw");
    if (v.empty()) return;
    Relation r;
    r.t1_s = v[0];
    r.t2_s = v[1];
    r.pose = {v[2], v[3], dpmap::wrapAngle(v[7])};
    r.line = n;
    out.push_back(r);
  });
  if (out.empty())
    throw UserError(origin + ": no relations (expected lines 't1 t2 x y z roll pitch yaw')");
  return out;
}

std::vector<Relation> readRelations(const std::string& path) {
  return parseRelations(readTextFileMaybeGz(path), path);
}

}  // namespace dpslam
