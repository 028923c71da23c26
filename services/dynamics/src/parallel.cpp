#include "dynamics/parallel.hpp"

#include <algorithm>

namespace uav::dynamics {

ParallelJobs::ParallelJobs(std::size_t threads) {
  for (std::size_t i = 1; i < threads; ++i) workers_.emplace_back([this] { work(); });
}

ParallelJobs::~ParallelJobs() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    quit_ = true;
  }
  start_.notify_all();
  for (auto& t : workers_) t.join();
}

std::size_t ParallelJobs::count_for(std::size_t jobs, std::size_t wanted) {
  if (wanted == 0) wanted = std::max(1u, std::thread::hardware_concurrency());
  return std::max<std::size_t>(1, std::min(jobs, wanted));
}

void ParallelJobs::run(std::size_t n, const std::function<void(std::size_t)>& job) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    job_ = &job;
    count_ = n;
    next_ = 0;
    finished_ = 0;
    errors_.assign(n, nullptr);
    ++generation_;
  }
  if (!workers_.empty()) start_.notify_all();
  take_jobs();
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [this] { return finished_ == count_; });
  job_ = nullptr;
  for (const auto& e : errors_) {
    if (e) std::rethrow_exception(e);
  }
}

void ParallelJobs::take_jobs() {
  std::unique_lock<std::mutex> lock(mutex_);
  while (job_ != nullptr && next_ < count_) {
    const std::size_t i = next_++;
    const auto* job = job_;
    lock.unlock();
    std::exception_ptr error;
    try {
      (*job)(i);
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    errors_[i] = error;
    if (++finished_ == count_) done_.notify_one();
  }
}

void ParallelJobs::work() {
  std::uint64_t seen = 0;
  std::unique_lock<std::mutex> lock(mutex_);
  while (true) {
    start_.wait(lock, [&] { return quit_ || generation_ != seen; });
    if (quit_) return;
    seen = generation_;
    lock.unlock();
    take_jobs();
    lock.lock();
  }
}

}  // namespace uav::dynamics
