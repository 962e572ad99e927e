// The fixed thread pool: tasks are handed out in index order through one atomic counter, so that
// when a task throws every lower index has already started; the lowest failing index is kept.
#include "terranav/core/thread_pool.h"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "terranav/core/error.h"
#include "terranav/core/log.h"

namespace terranav {
namespace {

std::atomic<int> g_num_threads{0};  // 0: hardware concurrency

// Set while this thread runs a task of any pool: a nested ParallelFor runs inline.
thread_local bool tls_in_task = false;
thread_local int tls_worker = 0;

class InTaskScope {
 public:
  explicit InTaskScope(int worker) : saved_in_(tls_in_task), saved_worker_(tls_worker) {
    tls_in_task = true;
    tls_worker = worker;
  }
  ~InTaskScope() {
    tls_in_task = saved_in_;
    tls_worker = saved_worker_;
  }
  InTaskScope(const InTaskScope&) = delete;
  InTaskScope& operator=(const InTaskScope&) = delete;

 private:
  bool saved_in_;
  int saved_worker_;
};

void RunInline(int64_t begin, int64_t end, const ThreadPool::Task& fn) {
  const int worker = tls_in_task ? tls_worker : 0;
  InTaskScope scope(worker);
  for (int64_t i = begin; i < end; ++i) fn(i, worker);
}

}  // namespace

void SetNumThreads(int n) {
  TN_CHECK(n >= 0, InvalidArgument,
           "SetNumThreads(n=" << n << "): must be >= 0 (0: hardware concurrency)");
  g_num_threads.store(n);
}

int NumThreads() {
  const int n = g_num_threads.load();
  return n > 0 ? n : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

int ResolveNumThreads(int requested) {
  TN_CHECK(requested >= 0, InvalidArgument,
           "num_threads=" << requested << ": must be >= 0 (0: the default, SetNumThreads)");
  return requested > 0 ? requested : NumThreads();
}

struct ThreadPool::Impl {
  std::vector<std::thread> workers;
  std::mutex run_mutex;  // one ParallelFor at a time
  std::mutex mutex;      // guards everything below except `next` and `failed`
  std::condition_variable wake, done;
  const Task* fn = nullptr;
  int64_t end = 0;
  std::atomic<int64_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  int64_t error_index = 0;
  int active = 0;
  uint64_t generation = 0;
  bool stop = false;

  void Work(int worker) {
    InTaskScope scope(worker);
    // `failed` is checked before an index is taken: every index taken runs, so all indices below
    // a failing one run too and the lowest failing index is the serial loop's.
    while (!failed.load(std::memory_order_relaxed)) {
      const int64_t i = next.fetch_add(1);
      if (i >= end) break;
      try {
        (*fn)(i, worker);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex);
        if (!error || i < error_index) {
          error = std::current_exception();
          error_index = i;
        }
        failed.store(true);
      }
    }
  }

  void Loop(int worker) {
    uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex);
        wake.wait(lock, [&] { return stop || generation != seen; });
        if (stop) return;
        seen = generation;
      }
      Work(worker);
      std::lock_guard<std::mutex> lock(mutex);
      if (--active == 0) done.notify_one();
    }
  }
};

ThreadPool::ThreadPool(int num_threads) : impl_(std::make_unique<Impl>()) {
  const int n = ResolveNumThreads(num_threads);
  for (int i = 1; i < n; ++i) {
    try {
      impl_->workers.emplace_back([impl = impl_.get(), i] { impl->Loop(i); });
    } catch (const std::system_error& e) {  // fewer threads, same results
      TN_LOG(kWarning, "ThreadPool: could only start " << i << " of " << n << " threads ("
                                                       << e.what() << ")");
      break;
    }
  }
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->stop = true;
  }
  impl_->wake.notify_all();
  for (std::thread& t : impl_->workers) t.join();
}

int ThreadPool::size() const { return static_cast<int>(impl_->workers.size()) + 1; }

void ThreadPool::ParallelFor(int64_t begin, int64_t end, const Task& fn) {
  if (end <= begin) return;
  Impl& p = *impl_;
  if (p.workers.empty() || end - begin == 1 || tls_in_task) {
    RunInline(begin, end, fn);
    return;
  }
  std::lock_guard<std::mutex> run(p.run_mutex);
  {
    std::lock_guard<std::mutex> lock(p.mutex);
    p.fn = &fn;
    p.end = end;
    p.next.store(begin);
    p.failed.store(false);
    p.error = nullptr;
    p.active = static_cast<int>(p.workers.size());
    ++p.generation;
  }
  p.wake.notify_all();
  p.Work(0);
  std::exception_ptr error;
  {
    std::unique_lock<std::mutex> lock(p.mutex);
    p.done.wait(lock, [&] { return p.active == 0; });
    p.fn = nullptr;
    error = std::exchange(p.error, nullptr);
  }
  if (error) std::rethrow_exception(error);
}

void ParallelFor(int64_t begin, int64_t end, const ThreadPool::Task& fn, int num_threads) {
  if (end <= begin) return;
  const int64_t n = std::min<int64_t>(ResolveNumThreads(num_threads), end - begin);
  if (n <= 1 || tls_in_task) {
    RunInline(begin, end, fn);
    return;
  }
  ThreadPool pool(static_cast<int>(n));
  pool.ParallelFor(begin, end, fn);
}

}  // namespace terranav
