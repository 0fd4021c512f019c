#pragma once
/// A minimal fixed pool for data-parallel loops. Work is split into contiguous chunks by index,
/// and every result is written by index, so the outcome never depends on the thread count.

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace dpmap {

class ThreadPool {
 public:
  /// `threads` = 0 means one per hardware core; 1 means run everything on the caller.
  explicit ThreadPool(std::size_t threads = 1);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  std::size_t threads() const { return workers_.size() + 1; }

  /// Calls f(begin, end) on disjoint chunks covering [0, n); returns when all are done.
  /// The first exception thrown by f is rethrown on the caller.
  void parallelFor(std::size_t n, const std::function<void(std::size_t, std::size_t)>& f);

 private:
  void workerLoop(std::size_t index);

  std::vector<std::thread> workers_;
  std::mutex mu_;
  std::condition_variable start_cv_, done_cv_;
  const std::function<void(std::size_t, std::size_t)>* job_ = nullptr;
  std::size_t job_n_ = 0;
  std::size_t generation_ = 0;
  std::size_t pending_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace dpmap
