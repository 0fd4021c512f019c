#pragma once
/// Cell payloads stored by the observation map. One storage engine, either payload.

#include <cstdint>

namespace dpmap {

/// The thesis's binary cell (§2.3, §5.1): a written cell is free or occupied; a cell with no
/// entry for a particle's ancestry is unknown.
struct BinaryCell {
  enum State : uint8_t { kFree = 0, kOccupied = 1 };
  /// No member initialiser, so that map entries can be packed (detail::CellEntry): a
  /// value-initialised BinaryCell{} is free; never leave one default-initialised.
  State state;
  bool occupied() const { return state == kOccupied; }
  friend bool operator==(BinaryCell a, BinaryCell b) { return a.state == b.state; }

  /// Deltas (see SensorModel::insertsDeltas): a delta that marks the cell occupied makes it
  /// occupied; otherwise the node's entry keeps the inherited value (free if unknown), exactly
  /// what a direct write that only sets `state = kOccupied` gives.
  static BinaryCell applyDelta(const BinaryCell* inherited, BinaryCell delta) {
    return delta.occupied() ? delta : (inherited ? *inherited : BinaryCell{});
  }
  static void addDelta(BinaryCell& value, BinaryCell delta) {
    if (delta.occupied()) value = delta;
  }
  /// See PenetrationCell::transparent: the thesis's sonar model reads every window cell, so
  /// no value is skipped.
  static bool transparent(BinaryCell) { return false; }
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

  /// Deltas (see SensorModel::insertsDeltas) add up: the same sums, in the same order, as
  /// direct `d_m += ...; h += ...` writes.
  static PenetrationCell applyDelta(const PenetrationCell* inherited, PenetrationCell delta) {
    PenetrationCell v = inherited ? *inherited : PenetrationCell{};
    addDelta(v, delta);
    return v;
  }
  static void addDelta(PenetrationCell& value, PenetrationCell delta) {
    value.d_m += delta.d_m;
    value.h += delta.h;
  }
  /// A value a reader may skip (MapView::readValuesOrSkip): traced through, never stopped in.
  /// A beam crosses it with probability exp(0) = 1 and no chance of ending there.
  static bool transparent(PenetrationCell v) { return v.h == 0 && v.d_m > 0; }
};

}  // namespace dpmap
