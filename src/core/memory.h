#pragma once
// The process's memory use, for reports and benchmarks.
#include <cstddef>

namespace um {

/// The largest resident set this process has had so far, in bytes (getrusage's ru_maxrss;
/// 0 where the system does not say). It never decreases: a stage's own peak is only known when
/// it is the largest so far.
std::size_t peak_memory_bytes();

/// The resident set now, in bytes (/proc/self/statm; 0 where unavailable).
std::size_t current_memory_bytes();

}  // namespace um
