// The library's one thread pool and its thread-count setting: a fixed set of workers that run the
// tasks of one ParallelFor at a time, the calling thread included. Every CPU path that uses
// threads goes through it, so that SetNumThreads() is honoured everywhere.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>

namespace terranav {

// Process-wide default thread count for CPU paths: n >= 1 threads, or 0 for the hardware
// concurrency (the default). Throws InvalidArgument for n < 0. Objects that own a pool (the fast
// stereo matcher) pick the new count up at their next call. Results never depend on it.
void SetNumThreads(int n);
// The resolved default thread count (>= 1).
int NumThreads();
// requested > 0: requested; otherwise NumThreads(). Throws InvalidArgument for requested < 0.
int ResolveNumThreads(int requested);

// fn(index, worker) for every index in [begin, end), worker in [0, size()) naming the thread
// (per-worker scratch). ParallelFor returns when every started task has finished. An exception
// thrown by a task is caught; no further tasks start, and the exception of the lowest index that
// threw (the one a serial loop would have thrown first) is rethrown in the caller. Concurrent
// ParallelFor calls on one pool from different threads run one after the other; a ParallelFor
// called from inside a task runs inline on that task's thread (nesting never deadlocks).
class ThreadPool {
 public:
  using Task = std::function<void(int64_t index, int worker)>;

  // num_threads > 0: that many threads (the caller counts as one); 0: NumThreads().
  explicit ThreadPool(int num_threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int size() const;  // threads running tasks, the caller included (>= 1)
  void ParallelFor(int64_t begin, int64_t end, const Task& fn);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// ParallelFor on a pool of ResolveNumThreads(num_threads) threads made for this call (for paths
// that run once per frame or less; hot loops own a ThreadPool).
void ParallelFor(int64_t begin, int64_t end, const ThreadPool::Task& fn, int num_threads = 0);

}  // namespace terranav
