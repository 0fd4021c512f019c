#pragma once
/// The order in which to score a filter's proposals: along a Z-order (Morton) curve over their
/// poses, so that poses close in space are scored one after the other. Nearby poses read nearby
/// cells, and a particle then finds the entries of its cells still in cache from the particles
/// scored just before it. Scores are kept per proposal, so the order changes no result.

#include "dpmap/Types.h"

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace dpmap {

class PoseOrder {
 public:
  /// The indices of `poses` sorted by the Z-order of (x, y, heading x 1 m), each quantised to
  /// 21 bits over the poses' common extent (heading taken in [-pi, pi]); equal keys keep index
  /// order. Poses must be finite. The result stays valid until the next call.
  const std::vector<std::size_t>& of(const std::vector<Pose2>& poses);

 private:
  std::vector<std::pair<uint64_t, std::size_t>> keyed_;
  std::vector<std::size_t> order_;
};

}  // namespace dpmap
