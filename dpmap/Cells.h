#pragma once
/// Cell payloads stored by the observation map. One storage engine, either payload.

#include <cstdint>

namespace dpmap {

/// The thesis's binary cell (§2.3, §5.1): a written cell is free or occupied; a cell with no
/// entry for a particle's ancestry is unknown.
struct BinaryCell {
  enum State : uint8_t { kFree = 0, kOccupied = 1 };
  State state = kFree;
  bool occupied() const { return state == kOccupied; }
  friend bool operator==(BinaryCell a, BinaryCell b) { return a.state == b.state; }
};

/// DP-SLAM 2.0's laser-penetration cell (Eliazar & Parr 2004): d = total length of beams traced
/// through the cell (metres), h = number of beams that stopped in it. A beam crossing length x
/// stops in the cell with probability 1 - exp(-x * h / d).
struct PenetrationCell {
  float d_m = 0;
  float h = 0;
  friend bool operator==(PenetrationCell a, PenetrationCell b) {
    return a.d_m == b.d_m && a.h == b.h;
  }
};

}  // namespace dpmap
