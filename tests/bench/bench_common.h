#pragma once
// What every benchmark measures the same way: wall-clock seconds and the peak resident memory.
#include <sys/resource.h>

#include <chrono>

namespace um::bench {

inline double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Peak resident set of this process so far, in KB.
inline long peak_rss_kb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss;
}

}  // namespace um::bench
