#pragma once
/// A vector of trivially copyable elements that keeps up to N of them inside itself and moves
/// them to a heap block only beyond that. Most cells of a DP map hold a single entry (the one
/// of the ancestor all particles share), so storing it in the cell's slot saves a read the
/// cache miss of reaching a separate heap block. The subset of std::vector the map uses.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <type_traits>

namespace dpmap {

template <class T, uint32_t N>
class InlineVector {
  static_assert(N >= 1, "InlineVector: at least one inline element");
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>,
                "InlineVector: elements are copied as bytes");

 public:
  using value_type = T;
  using iterator = T*;
  using const_iterator = const T*;

  InlineVector() = default;
  InlineVector(const InlineVector& o) { assign(o); }
  InlineVector& operator=(const InlineVector& o) {
    if (this != &o) {
      size_ = 0;
      assign(o);
    }
    return *this;
  }
  ~InlineVector() { release(); }

  T* data() { return onHeap() ? s_.heap : s_.inline_; }
  const T* data() const { return onHeap() ? s_.heap : s_.inline_; }
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::size_t capacity() const { return cap_; }
  /// Bytes held outside the object (0 while the elements fit inline).
  std::size_t heapBytes() const { return onHeap() ? std::size_t{cap_} * sizeof(T) : 0; }

  T* begin() { return data(); }
  T* end() { return data() + size_; }
  const T* begin() const { return data(); }
  const T* end() const { return data() + size_; }
  std::reverse_iterator<const T*> rbegin() const { return std::reverse_iterator<const T*>(end()); }
  std::reverse_iterator<const T*> rend() const { return std::reverse_iterator<const T*>(begin()); }
  T& operator[](std::size_t i) { return data()[i]; }
  const T& operator[](std::size_t i) const { return data()[i]; }
  T& back() { return data()[size_ - 1]; }
  const T& back() const { return data()[size_ - 1]; }

  void push_back(const T& v) {
    if (size_ == cap_) {
      const T copy = v;  // v may live in this vector
      grow(2 * cap_);
      data()[size_++] = copy;
      return;
    }
    data()[size_++] = v;
  }
  /// New elements are value-initialised.
  void resize(std::size_t n) {
    if (n > cap_) grow(static_cast<uint32_t>(n));
    for (std::size_t i = size_; i < n; ++i) data()[i] = T{};
    size_ = static_cast<uint32_t>(n);
  }
  void clear() { size_ = 0; }
  /// Gives back unused heap capacity; elements that fit inline move back inside.
  void shrink_to_fit() {
    if (!onHeap() || size_ == cap_) return;
    T* old = s_.heap;
    if (size_ <= N) {
      std::memcpy(static_cast<void*>(s_.inline_), old, size_ * sizeof(T));
      cap_ = N;
    } else {
      s_.heap = new T[size_];
      std::memcpy(static_cast<void*>(s_.heap), old, size_ * sizeof(T));
      cap_ = size_;
    }
    delete[] old;
  }

 private:
  bool onHeap() const { return cap_ > N; }
  void grow(uint32_t cap) {
    T* block = new T[cap];
    std::memcpy(static_cast<void*>(block), data(), size_ * sizeof(T));
    release();
    s_.heap = block;
    cap_ = cap;
  }
  void release() {
    if (onHeap()) delete[] s_.heap;
    cap_ = N;
  }
  void assign(const InlineVector& o) {
    if (o.size_ > cap_) grow(o.size_);
    std::memcpy(static_cast<void*>(data()), o.data(), o.size_ * sizeof(T));
    size_ = o.size_;
  }

  union Storage {
    Storage() {}  // elements are created by assignment (trivially copyable)
    T inline_[N];
    T* heap;
  } s_;
  uint32_t size_ = 0;
  uint32_t cap_ = N;  ///< N: inline; more: s_.heap holds cap_ elements
};

}  // namespace dpmap
