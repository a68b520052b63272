#include "util/worker_pool.h"

#include <linux/futex.h>
#include <pthread.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <climits>

namespace hydra {
namespace {

constexpr int kSpins = 1 << 17;  // ~100 us: covers the gap between two ops of a step

void FutexWait(std::atomic<int>* word, int expected) {
  syscall(SYS_futex, reinterpret_cast<int*>(word), FUTEX_WAIT_PRIVATE, expected, nullptr, nullptr,
          0);
}
void FutexWakeAll(std::atomic<int>* word) {
  syscall(SYS_futex, reinterpret_cast<int*>(word), FUTEX_WAKE_PRIVATE, INT_MAX, nullptr, nullptr,
          0);
}

// Spins, then sleeps, until *word != value.
void WaitWhileEqual(std::atomic<int>* word, int value) {
  for (int i = 0; i < kSpins; ++i)
    if (word->load(std::memory_order_acquire) != value) return;
  while (word->load(std::memory_order_acquire) == value) FutexWait(word, value);
}

}  // namespace

WorkerPool::WorkerPool(int participants, int first_cpu)
    : participants_(participants < 1 ? 1 : participants), first_cpu_(first_cpu) {
  for (int i = 1; i < participants_; ++i) threads_.emplace_back([this, i] { WorkerLoop(i); });
  const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
  for (int i = 1; first_cpu_ >= 0 && cpus > 0 && i < participants_; ++i) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<int>((first_cpu_ + i) % cpus), &set);
    pthread_setaffinity_np(threads_[i - 1].native_handle(), sizeof(set), &set);
  }
}

WorkerPool::~WorkerPool() {
  stop_.store(true, std::memory_order_release);
  generation_.fetch_add(1, std::memory_order_acq_rel);
  FutexWakeAll(&generation_);
  for (auto& t : threads_) t.join();
}

void WorkerPool::Run(Task task, void* context) {
  if (participants_ == 1) {
    task(context, 0, 1);
    return;
  }
  task_ = task;
  context_ = context;
  pending_.store(participants_ - 1, std::memory_order_release);
  generation_.fetch_add(1, std::memory_order_acq_rel);
  FutexWakeAll(&generation_);
  task(context, 0, participants_);
  for (int left; (left = pending_.load(std::memory_order_acquire)) != 0;)
    WaitWhileEqual(&pending_, left);
}

void WorkerPool::WorkerLoop(int index) {
  int seen = 0;
  for (;;) {
    WaitWhileEqual(&generation_, seen);
    seen = generation_.load(std::memory_order_acquire);
    if (stop_.load(std::memory_order_acquire)) return;
    task_(context_, index, participants_);
    if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) FutexWakeAll(&pending_);
  }
}

}  // namespace hydra
