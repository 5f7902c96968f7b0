// Opening benchmark: reads series with Ultramesh's readers and, in the same run, with the
// alternative a user would script (Python's ElementTree via ../shared/tools/count_series.py,
// the parser PyReconstruct's legacy importer also builds on), and prints both and their ratio.
//
// usage: bench_open [--repeat N] [--no-python] [SERIES ...]   (default: the shared Harris-lab series)
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "io/readers.h"

namespace fs = std::filesystem;

static double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

static long rss_kib() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  return 0;
}

static double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0 : v[v.size() / 2];
}

int main(int argc, char** argv) {
  int repeat = 5;
  bool python = true;
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--repeat" && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else if (a == "--no-python") python = false;
    else inputs.emplace_back(a);
  }
  const fs::path data = ULTRAMESH_SHARED_DATA;
  if (inputs.empty()) {
    inputs = {data / "reconstruct/pyrecon_test_series/excelTool/excel.ser",
              data / "reconstruct/pyrecon_test_series/calibrationTool/calibration.ser"};
  }
  const fs::path counter = data / "../tools/count_series.py";
  python = python && fs::exists(counter) && fs::exists("/usr/bin/python3");

  std::printf("| series | sections | contours | points | Ultramesh median of %d (s) | RSS after read (MiB) | bytes/point | Python ElementTree (s) | ratio |\n", repeat);
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const fs::path& in : inputs) {
    if (!fs::exists(in)) {
      std::fprintf(stderr, "skip %s: not found\n", in.string().c_str());
      continue;
    }
    std::vector<double> times;
    um::SeriesStats st;
    long rss_delta = 0;
    for (int r = 0; r < repeat; ++r) {
      const long before = rss_kib();
      um::Progress progress;
      const double t0 = now();
      um::Series s = um::read_any(in, progress);
      times.push_back(now() - t0);
      rss_delta = std::max(rss_delta, rss_kib() - before);
      st = um::compute_stats(s);
    }
    double py = 0;
    if (python) {
      std::vector<double> pt;
      for (int r = 0; r < std::min(repeat, 3); ++r) {
        const std::string cmd = "/usr/bin/python3 '" + counter.string() + "' '" + in.string() + "' > /dev/null";
        const double t0 = now();
        if (std::system(cmd.c_str()) != 0) break;
        pt.push_back(now() - t0);
      }
      py = median(pt);
    }
    const double t = median(times);
    std::printf("| %s | %zu | %zu | %zu | %.3f | %.1f | %.0f | %s | %s |\n", in.filename().string().c_str(),
                st.sections, st.contours, st.points, t, rss_delta / 1024.0,
                st.points ? rss_delta * 1024.0 / static_cast<double>(st.points) : 0.0,
                py > 0 ? std::to_string(py).substr(0, 5).c_str() : "n/a",
                py > 0 ? (std::to_string(py / t).substr(0, 5) + "x").c_str() : "n/a");
  }
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  std::printf("\npeak RSS of the benchmark process: %.1f MiB\n", ru.ru_maxrss / 1024.0);
  return 0;
}
