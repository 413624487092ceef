#pragma once
// Independent runs spread over threads: each task is one run from start to end, so the
// results do not depend on the thread count, only the wall time does.
#include <cstddef>
#include <functional>

namespace clothcmp {

// The threads a command uses for --threads N: N capped at the cores (one per core when
// N <= 0), at least one. More threads than cores only cost memory and start-up.
int worker_threads(int requested);

// Runs task(0..count-1) on up to `threads` threads (at least one, at most one per task;
// the calling thread is one of them), tasks taken in index order; the first task's
// exception, by index, is rethrown after all have finished. When a thread cannot start
// (std::system_error: no memory for its stack, a process limit), the tasks run on the
// threads that did, the calling thread at least.
void parallel_tasks(std::size_t count, int threads, const std::function<void(std::size_t)>& task);

}  // namespace clothcmp
