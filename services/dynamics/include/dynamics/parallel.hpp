// Runs the jobs of one tick (each vehicle's integration) on several threads. Each vehicle's body
// is its own Simbody system, touched by one job only, so which thread runs a job does not change
// its result: a run stays bit-identical whatever the thread count.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace uav::dynamics {

class ParallelJobs {
 public:
  // `threads` in all, the caller's included (at least 1: 1 runs every job in the caller).
  explicit ParallelJobs(std::size_t threads);
  ~ParallelJobs();
  ParallelJobs(const ParallelJobs&) = delete;
  ParallelJobs& operator=(const ParallelJobs&) = delete;

  // Runs job(0) .. job(n - 1), each once, on the workers and the calling thread, and returns when
  // all are done. Rethrows the exception of the lowest-numbered job that threw (the others still
  // ran).
  void run(std::size_t n, const std::function<void(std::size_t)>& job);
  std::size_t threads() const { return workers_.size() + 1; }

  // The thread count for `jobs` jobs a tick: `wanted` (0: one per core), at most one per job.
  static std::size_t count_for(std::size_t jobs, std::size_t wanted);

 private:
  // Takes jobs until none is left; called with mutex_ unlocked.
  void take_jobs();
  void work();

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable start_, done_;
  std::uint64_t generation_ = 0;  // one per run()
  bool quit_ = false;
  // The current run: its jobs, the next job to take, how many are done, the failures.
  const std::function<void(std::size_t)>* job_ = nullptr;
  std::size_t count_ = 0, next_ = 0, finished_ = 0;
  std::vector<std::exception_ptr> errors_;
};

}  // namespace uav::dynamics
