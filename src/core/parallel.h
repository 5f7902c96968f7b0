#pragma once
// A minimal parallel loop over independent items, for work whose results go to per-item slots
// (so the output does not depend on the number of threads).
#include <cstddef>
#include <functional>

#include "core/progress.h"

namespace um {

/// Calls fn(i) once for each i in [0, n) on up to `threads` threads (0: one per core; the
/// calling thread is one of them). After each item, progress.advance(items done / n) within the
/// caller's current stage. The first exception thrown by fn stops the remaining items and is
/// rethrown here, once every thread has finished.
void parallel_for(std::size_t n, std::size_t threads, const std::function<void(std::size_t)>& fn,
                  Progress& progress);

/// The number of threads parallel_for uses for `threads` (0: one per core) and n items.
std::size_t parallel_threads(std::size_t n, std::size_t threads);

}  // namespace um
