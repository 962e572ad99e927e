// The thread pool: every index runs once, exceptions reach the caller (the lowest failing index),
// empty and nested ranges, 1 and N threads, and the process-wide thread count.
#include "terranav/core/thread_pool.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

#include "terranav/core/error.h"

namespace terranav {
namespace {

class ThreadPoolSetting : public ::testing::Test {
 protected:
  void TearDown() override { SetNumThreads(0); }
};

TEST(ThreadPool, EveryIndexRunsOnceAtAnyThreadCount) {
  for (int threads : {1, 2, 3, 8}) {
    SCOPED_TRACE(threads);
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    for (int64_t begin : {int64_t{0}, int64_t{5}, int64_t{-7}}) {
      const int64_t end = begin + 1000;
      std::vector<std::atomic<int>> hits(1000);
      std::vector<std::atomic<int>> workers(static_cast<size_t>(threads));
      pool.ParallelFor(begin, end, [&](int64_t i, int worker) {
        hits[static_cast<size_t>(i - begin)].fetch_add(1);
        ASSERT_GE(worker, 0);
        ASSERT_LT(worker, threads);
        workers[static_cast<size_t>(worker)].fetch_add(1);
      });
      for (size_t k = 0; k < hits.size(); ++k)
        ASSERT_EQ(hits[k].load(), 1) << "index " << begin + int64_t(k);
      int total = 0;
      for (auto& w : workers) total += w.load();
      EXPECT_EQ(total, 1000);
    }
  }
}

TEST(ThreadPool, EmptyAndSingleRanges) {
  ThreadPool pool(4);
  int calls = 0;
  pool.ParallelFor(0, 0, [&](int64_t, int) { ++calls; });
  pool.ParallelFor(5, 3, [&](int64_t, int) { ++calls; });
  EXPECT_EQ(calls, 0);
  pool.ParallelFor(7, 8, [&](int64_t i, int worker) {
    EXPECT_EQ(i, 7);
    EXPECT_EQ(worker, 0);  // one task runs on the caller
    ++calls;
  });
  EXPECT_EQ(calls, 1);
  ParallelFor(
      0, 0, [&](int64_t, int) { ++calls; }, 4);
  EXPECT_EQ(calls, 1);
}

TEST(ThreadPool, ExceptionReachesTheCallerNotTerminate) {
  for (int threads : {1, 2, 4}) {
    SCOPED_TRACE(threads);
    ThreadPool pool(threads);
    for (int round = 0; round < 20; ++round) {
      try {
        pool.ParallelFor(0, 500, [&](int64_t i, int) {
          if (i == 123 || i == 124 || i == 400) TN_THROW(InvalidArgument, "task " << i);
        });
        ADD_FAILURE() << "no exception";
      } catch (const InvalidArgument& e) {
        // The serial loop's first failure, whatever the interleaving.
        EXPECT_EQ(std::string(e.what()), "task 123");
      }
    }
    // The pool is still usable after a failure.
    std::atomic<int> n{0};
    pool.ParallelFor(0, 100, [&](int64_t, int) { n.fetch_add(1); });
    EXPECT_EQ(n.load(), 100);
  }
  // Not only terranav errors: any exception type is carried.
  EXPECT_THROW(ParallelFor(
                   0, 64,
                   [](int64_t i, int) {
                     if (i == 63) throw std::out_of_range("x");
                   },
                   3),
               std::out_of_range);
}

TEST(ThreadPool, NestedParallelForRunsInlineWithoutDeadlock) {
  ThreadPool pool(4);
  std::vector<std::atomic<int>> hits(40 * 30);
  pool.ParallelFor(0, 40, [&](int64_t i, int outer_worker) {
    pool.ParallelFor(0, 30, [&](int64_t j, int inner_worker) {
      EXPECT_EQ(inner_worker, outer_worker);  // same thread, same scratch
      hits[static_cast<size_t>(i * 30 + j)].fetch_add(1);
    });
    ParallelFor(
        0, 3, [&](int64_t, int) {}, 4);  // the free function nests too
  });
  for (auto& h : hits) ASSERT_EQ(h.load(), 1);
  // An exception from a nested loop reaches the outermost caller.
  EXPECT_THROW(pool.ParallelFor(0, 8,
                                [&](int64_t, int) {
                                  pool.ParallelFor(0, 8, [](int64_t j, int) {
                                    if (j == 5) throw std::runtime_error("inner");
                                  });
                                }),
               std::runtime_error);
}

TEST(ThreadPool, ResultsIndependentOfThreadCount) {
  auto run = [](int threads) {
    std::vector<double> out(10007);
    ParallelFor(
        0, static_cast<int64_t>(out.size()),
        [&](int64_t i, int) {
          double v = 0;
          for (int k = 1; k <= 50; ++k) v += 1.0 / (static_cast<double>(i) + k);
          out[static_cast<size_t>(i)] = v;
        },
        threads);
    return out;
  };
  const std::vector<double> one = run(1);
  EXPECT_EQ(run(2), one);
  EXPECT_EQ(run(5), one);
}

TEST_F(ThreadPoolSetting, SetNumThreadsIsTheDefault) {
  SetNumThreads(3);
  EXPECT_EQ(NumThreads(), 3);
  EXPECT_EQ(ResolveNumThreads(0), 3);
  EXPECT_EQ(ResolveNumThreads(2), 2);
  EXPECT_EQ(ThreadPool().size(), 3);
  SetNumThreads(1);
  EXPECT_EQ(ThreadPool().size(), 1);
  SetNumThreads(0);
  EXPECT_GE(NumThreads(), 1);
  try {
    SetNumThreads(-2);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("n=-2"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ResolveNumThreads(-1), InvalidArgument);
}

}  // namespace
}  // namespace terranav
