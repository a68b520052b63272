// WorkerPool: a fixed set of threads created once (at Policy load). Run()
// hands each of `workers()` participants (the caller is participant 0) one
// task index and returns when all are done. Run() allocates nothing, takes no
// lock and creates no thread: hand-off is an atomic generation counter that
// workers spin on briefly, then sleep on with a futex.
#pragma once

#include <atomic>
#include <thread>
#include <type_traits>
#include <vector>

namespace hydra {

class WorkerPool {
 public:
  using Task = void (*)(void* context, int index, int count);

  // participants >= 1: participants - 1 threads; first_cpu >= 0 pins thread
  // i to CPU (first_cpu + i) % CPUs.
  explicit WorkerPool(int participants, int first_cpu = -1);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int workers() const { return participants_; }
  // Calls task(context, i, workers()) for every i, i = 0 on the caller.
  void Run(Task task, void* context);

 private:
  void WorkerLoop(int index);

  const int participants_;
  const int first_cpu_;
  std::vector<std::thread> threads_;
  std::atomic<int> generation_{0};
  std::atomic<int> pending_{0};
  std::atomic<bool> stop_{false};
  Task task_ = nullptr;
  void* context_ = nullptr;
};

// Calls fn(i, n) for every participant i of the n = pool->workers() (i = 0
// on the caller) and returns when all are done. fn is any callable, passed
// by reference: no allocation, no copy. Splits that depend only on (i, n)
// keep outputs bitwise the same for any worker count.
template <class Fn>
void ParallelFor(WorkerPool* pool, const Fn& fn) {
  pool->Run([](void* f, int i, int n) { (*static_cast<const Fn*>(f))(i, n); },
            const_cast<void*>(static_cast<const void*>(&fn)));
}

}  // namespace hydra
