#pragma once
/// The observation map of DP-SLAM (thesis §4.2, §5.1): one grid shared by all particles. Each
/// cell holds the entries written by the ancestry nodes that observed it, keyed by node id.
/// The grid is stored in square tiles allocated on first write and grows automatically in any
/// direction; DPMap keeps each cell's entries in ancestry pre-order, so a read is a binary search.

#include "dpmap/InlineVector.h"
#include "dpmap/Types.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

namespace dpmap {

namespace detail {
/// One node's entry in a cell. A payload whose size is not a multiple of 4 bytes (the binary
/// cell's one byte) is packed against the ids, without padding: 9 bytes instead of 12, which
/// took the 10,000-particle sonar run from 503 to 459 MB and its steps 3 % faster (x86-64 reads
/// the unaligned ids at no cost). Packing needs a trivial payload (no member initialisers).
template <class Cell, bool kPacked = sizeof(Cell) % sizeof(uint32_t) != 0>
struct CellEntry {
  NodeId node;
  uint32_t up;  ///< DPMap: index of the nearest entry of an ancestor, or kNoUp
  Cell value;
};
template <class Cell>
struct __attribute__((packed)) CellEntry<Cell, true> {
  NodeId node;
  uint32_t up;
  Cell value;
};
}  // namespace detail

template <class Cell>
class DPMap;

template <class Cell>
class ObservationMap {
 public:
  static constexpr uint32_t kNoUp = 0xffffffffu;
  using Entry = detail::CellEntry<Cell>;
  static_assert(sizeof(Cell) % sizeof(uint32_t) == 0 || sizeof(Entry) == 8 + sizeof(Cell),
                "ObservationMap: a payload of odd size must be trivial, so its entries pack");
  /// A cell's entries: as many as fit in 16 bytes (at least one) are kept in the slot itself.
  using Entries = InlineVector<Entry, std::max<uint32_t>(1, 16 / sizeof(Entry))>;
  /// The entries of one cell. DPMap keeps entries[0, sorted) in the pre-order of its ancestry
  /// index; entries written since then are appended unsorted. `flags` is DPMap's bookkeeping.
  struct Slot {
    Entries entries;
    uint32_t sorted = 0;
    uint32_t flags = 0;
    bool empty() const { return entries.empty(); }
  };

  static constexpr int kTileBits = 4;  // 16 x 16 cells per tile
  static constexpr int kTileSize = 1 << kTileBits;

  ObservationMap() = default;
  ObservationMap(const ObservationMap&) = delete;
  ObservationMap& operator=(const ObservationMap&) = delete;

  /// The slot of a cell, or nullptr if no node ever wrote inside its tile.
  const Slot* find(CellIndex c) const {
    const Tile* t = tile(c.x >> kTileBits, c.y >> kTileBits);
    return t ? &t->cells[local(c)] : nullptr;
  }
  /// The slot of a cell, allocating (and growing the grid) as needed. Slots never move. The
  /// caller may change the slot: the summary is not fresh until it is next made (DPMap).
  Slot& at(CellIndex c) {
    const int32_t tx = c.x >> kTileBits, ty = c.y >> kTileBits;
    if (!inBounds(tx, ty)) grow(tx, ty);
    auto& slot = tiles_[index(tx, ty)];
    if (!slot) {
      slot = std::make_unique<Tile>();
      slot->tx = tx;
      slot->ty = ty;
      ++tile_count_;
    }
    Tile& t = *slot;
    const std::size_t k = local(c);
    t.touched[k >> 6] |= uint64_t{1} << (k & 63);
    // A tile's first touch happens on one thread: applyDeltas allocates (touches) every tile it
    // writes before its threads start, and each tile is then written by one thread only.
    if (!t.stale) {
      t.stale = true;
      stale_.push_back(&t);
    }
    return t.cells[k];
  }

  /// True if no cell was reached through at() since the summary was last made: only then do
  /// summary() and findWithEntries() answer for the map as it is.
  bool summaryFresh() const { return stale_.empty(); }
  /// What every map reads at a cell, as far as the last summary could tell without a search.
  enum class Summary : uint8_t {
    kSearch,       ///< nothing known: search the cell's entries
    kUnknown,      ///< no entries: unknown to every node
    kTransparent,  ///< every entry's value passes the summary's predicate, and one is the root's
  };
  Summary summary(CellIndex c) const {
    const int32_t tx = c.x >> kTileBits, ty = c.y >> kTileBits;
    if (!inBounds(tx, ty)) return Summary::kUnknown;
    const TileSummary& sum = summary_[index(tx, ty)];
    const std::size_t k = local(c);
    const uint64_t bit = uint64_t{1} << (k & 63);
    if (sum.unknown[k >> 6] & bit) return Summary::kUnknown;
    return (sum.transparent[k >> 6] & bit) ? Summary::kTransparent : Summary::kSearch;
  }
  /// The slot of a cell unless its summary says it has no entries (then nullptr), for readers
  /// that would only find it empty: the slot itself is not loaded. Needs a fresh summary.
  const Slot* findWithEntries(CellIndex c) const {
    const int32_t tx = c.x >> kTileBits, ty = c.y >> kTileBits;
    if (!inBounds(tx, ty)) return nullptr;
    const std::size_t i = index(tx, ty), k = local(c);
    // Cells of a tile never allocated are unknown in its summary (the bits' initial value).
    if ((summary_[i].unknown[k >> 6] >> (k & 63)) & 1) return nullptr;
    return &tiles_[i]->cells[k];
  }

  /// The entry of `node` in `e` by linear search, or nullptr.
  static const Entry* findEntry(const Entries& e, NodeId node) {
    for (auto it = e.rbegin(); it != e.rend(); ++it)
      if (it->node == node) return &*it;
    return nullptr;
  }

  std::size_t tileCount() const { return tile_count_; }
  /// Tile-aligned bounds of the allocated area, in cells: [min_x, max_x) x [min_y, max_y).
  bool empty() const { return tiles_.empty(); }
  int32_t minX() const { return tx0_ * kTileSize; }
  int32_t minY() const { return ty0_ * kTileSize; }
  int32_t maxX() const { return (tx0_ + tw_) * kTileSize; }
  int32_t maxY() const { return (ty0_ + th_) * kTileSize; }

  /// Calls f(CellIndex, const Slot&) for every allocated cell with entries.
  template <class F>
  void forEachCell(F&& f) const {
    for (int32_t j = 0; j < th_; ++j)
      for (int32_t i = 0; i < tw_; ++i) {
        const Tile* t = tiles_[static_cast<std::size_t>(j) * tw_ + i].get();
        if (!t) continue;
        for (int k = 0; k < kTileSize * kTileSize; ++k)
          if (!t->cells[k].empty())
            f(CellIndex{(tx0_ + i) * kTileSize + (k & (kTileSize - 1)),
                        (ty0_ + j) * kTileSize + (k >> kTileBits)},
              t->cells[k]);
      }
  }

  /// Approximate heap bytes used by the grid and its entries.
  std::size_t memoryBytes() const {
    std::size_t b = tiles_.capacity() * sizeof(std::unique_ptr<Tile>) + tile_count_ * sizeof(Tile) +
                    summary_.capacity() * sizeof(TileSummary);
    for (const auto& t : tiles_)
      if (t)
        for (const auto& e : t->cells) b += e.entries.heapBytes();
    return b;
  }

 private:
  // Made by DPMap only (it owns the predicate's meaning and when the summary is made).
  template <class>
  friend class DPMap;
  /// Summarising: every cell reached through at() since the last summary gets kUnknown if its
  /// slot is empty, else what `transparent(slot)` says (true: kTransparent, false: kSearch). The
  /// caller owns the meaning: a cell's summary is only made again once at() reached it, so
  /// `transparent` must only say true of slots that no change but one through at() can falsify.
  /// summarizeTiles(b, e, f) for ranges covering [0, staleTiles()), possibly at once on several
  /// threads, then endSummary().
  std::size_t staleTiles() const { return stale_.size(); }
  template <class F>
  void summarizeTiles(std::size_t begin, std::size_t end, F&& transparent) const {
    for (std::size_t i = begin; i < end; ++i) {
      Tile* t = stale_[i];
      summarizeTile(*t, summary_[index(t->tx, t->ty)], transparent);
      t->stale = false;
    }
  }
  /// Summarises the touched cells of the tile holding c now, while they are in cache (the
  /// tile stays listed; its cells are not summarised again unless at() reaches them again).
  /// Callers on several threads must own the tiles they pass.
  template <class F>
  void summarizeTileOf(CellIndex c, F&& transparent) const {
    const int32_t tx = c.x >> kTileBits, ty = c.y >> kTileBits;
    if (!inBounds(tx, ty)) return;
    const std::size_t i = index(tx, ty);
    if (Tile* t = tiles_[i].get()) summarizeTile(*t, summary_[i], transparent);
  }
  void endSummary() const { stale_.clear(); }
  struct Tile {
    Slot cells[kTileSize * kTileSize];
    uint64_t touched[4] = {};  // cells reached through at() since they were last summarised
    int32_t tx = 0, ty = 0;    // tile coordinates
    bool stale = false;        // listed in stale_
  };
  /// A tile's summary bits, one per cell (local index), as the last summary found the cell.
  /// Kept apart from the tiles, in one array laid out as tiles_: a reader gets a cell's bits with
  /// one load, without first loading its tile's pointer.
  struct alignas(64) TileSummary {
    uint64_t unknown[4] = {~uint64_t{0}, ~uint64_t{0}, ~uint64_t{0}, ~uint64_t{0}};
    uint64_t transparent[4] = {};
  };
  static_assert(kTileSize * kTileSize == 256, "ObservationMap: summary bits assume 256 cells");
  template <class F>
  static void summarizeTile(Tile& t, TileSummary& sum, F&& transparent) {
    for (std::size_t w = 0; w < 4; ++w) {
      for (uint64_t bits = t.touched[w]; bits != 0; bits &= bits - 1) {
        const std::size_t k = w * 64 + static_cast<std::size_t>(__builtin_ctzll(bits));
        const uint64_t bit = uint64_t{1} << (k & 63);
        const Slot& s = t.cells[k];
        const bool unknown = s.empty();
        sum.unknown[w] = unknown ? sum.unknown[w] | bit : sum.unknown[w] & ~bit;
        sum.transparent[w] =
            !unknown && transparent(s) ? sum.transparent[w] | bit : sum.transparent[w] & ~bit;
      }
      t.touched[w] = 0;
    }
  }
  static std::size_t local(CellIndex c) {
    return static_cast<std::size_t>(((c.y & (kTileSize - 1)) << kTileBits) |
                                    (c.x & (kTileSize - 1)));
  }
  bool inBounds(int32_t tx, int32_t ty) const {
    return tx >= tx0_ && ty >= ty0_ && tx < tx0_ + tw_ && ty < ty0_ + th_;
  }
  std::size_t index(int32_t tx, int32_t ty) const {
    return static_cast<std::size_t>(ty - ty0_) * static_cast<std::size_t>(tw_) +
           static_cast<std::size_t>(tx - tx0_);
  }
  const Tile* tile(int32_t tx, int32_t ty) const {
    return inBounds(tx, ty) ? tiles_[index(tx, ty)].get() : nullptr;
  }
  void grow(int32_t tx, int32_t ty) {
    // New bounds cover the old ones and (tx, ty), with a margin of half the current size so
    // that a robot driving away triggers O(log distance) re-layouts, not one per tile.
    int64_t x0 = tiles_.empty() ? tx : std::min<int64_t>(tx0_, tx);
    int64_t y0 = tiles_.empty() ? ty : std::min<int64_t>(ty0_, ty);
    int64_t x1 = tiles_.empty() ? tx + 1 : std::max<int64_t>(int64_t{tx0_} + tw_, int64_t{tx} + 1);
    int64_t y1 = tiles_.empty() ? ty + 1 : std::max<int64_t>(int64_t{ty0_} + th_, int64_t{ty} + 1);
    const int64_t mx = std::max<int64_t>(4, (x1 - x0) / 2),
                  my = std::max<int64_t>(4, (y1 - y0) / 2);
    if (tx < tx0_ || tiles_.empty()) x0 -= mx;
    if (tx >= tx0_ + tw_ || tiles_.empty()) x1 += mx;
    if (ty < ty0_ || tiles_.empty()) y0 -= my;
    if (ty >= ty0_ + th_ || tiles_.empty()) y1 += my;
    constexpr int64_t kMinTile = std::numeric_limits<int32_t>::min() >> kTileBits;
    constexpr int64_t kMaxTile = (std::numeric_limits<int32_t>::max() >> kTileBits) + 1;
    x0 = std::max(x0, kMinTile);
    y0 = std::max(y0, kMinTile);
    x1 = std::min(x1, kMaxTile);
    y1 = std::min(y1, kMaxTile);
    if ((x1 - x0) * (y1 - y0) > (int64_t{1} << 31))
      throw InvalidArgument("observation map: the map would span more than 2^31 tiles");
    std::vector<std::unique_ptr<Tile>> next(static_cast<std::size_t>((x1 - x0) * (y1 - y0)));
    std::vector<TileSummary> next_summary(next.size());
    for (int32_t j = 0; j < th_; ++j)
      for (int32_t i = 0; i < tw_; ++i) {
        const auto to = static_cast<std::size_t>((ty0_ + j - y0) * (x1 - x0) + (tx0_ + i - x0));
        const auto from = static_cast<std::size_t>(j) * tw_ + i;
        next[to] = std::move(tiles_[from]);
        next_summary[to] = summary_[from];
      }
    tiles_ = std::move(next);
    summary_ = std::move(next_summary);
    tx0_ = static_cast<int32_t>(x0);
    ty0_ = static_cast<int32_t>(y0);
    tw_ = static_cast<int32_t>(x1 - x0);
    th_ = static_cast<int32_t>(y1 - y0);
  }

  std::vector<std::unique_ptr<Tile>> tiles_;
  mutable std::vector<TileSummary> summary_;  // by tile, as tiles_ (summarize is a const step)
  mutable std::vector<Tile*> stale_;          // tiles with touched cells
  int32_t tx0_ = 0, ty0_ = 0, tw_ = 0, th_ = 0;
  std::size_t tile_count_ = 0;
};

}  // namespace dpmap
