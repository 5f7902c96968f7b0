// Scaling of the whole forest pipeline (curate, tile, separate, certify each object, certify the
// forest, write) with the number of sections, the number of objects and the number of threads
// (issue 11's figures). Each run is its own `ultramesh-cli reconstruct` process, so that its
// peak memory (wait4's ru_maxrss) is its own; stage times come from its report.json.
//
//   ./build/tests/bench/bench_scaling [--cli build/src/ultramesh-cli] [--work /tmp/um_scaling]
//                                     [--series SERIES]...   (real series for the thread rows)
//
// Phantoms: the bundled generator (algo/phantom.h) with 50, 100, 200, 400 sections (10 objects
// in a 3 µm field), then 100 sections with 8, 16, 32, 64 axons in a field grown with the square
// root of their number (the same density of objects), each with 4 deliberate overlaps per 8
// axons; then threads 1, 2, 4 on the 200-section phantom and on every --series. Each of those
// again in blocks of --block-slabs slabs (default 16; reconstruct --block-slabs), and the
// blocked run as 1, 2 and 4 MPI ranks of one thread each (mpirun, when it is there; wait4's peak
// is then the largest rank's).
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "algo/phantom.h"
#include "core/progress.h"
#include "io/readers.h"

namespace fs = std::filesystem;

namespace {

struct Run {
  bool ok = false;
  double wall = 0;
  double peak_gib = 0;
  nlohmann::json report;
};

// Runs the command, waits for it, and returns its wall time and peak resident memory.
Run run(const std::vector<std::string>& argv, const fs::path& out) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    if (std::FILE* null = std::fopen("/dev/null", "w")) {
      dup2(fileno(null), 1);
      dup2(fileno(null), 2);
    }
    execv(args[0], args.data());
    _exit(127);
  }
  Run r;
  int status = 0;
  struct rusage usage {};
  if (pid < 0 || wait4(pid, &status, 0, &usage) < 0) return r;
  r.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.peak_gib = static_cast<double>(usage.ru_maxrss) / (1024.0 * 1024.0);
  r.ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  std::ifstream in(out / "report.json");
  if (in) r.report = nlohmann::json::parse(in, nullptr, false);
  return r;
}

double stage(const Run& r, const char* name) {
  if (!r.report.is_object() || !r.report.contains("seconds") || !r.report["seconds"].contains(name)) return NAN;
  return r.report["seconds"][name].get<double>();
}

std::string verdict(const Run& r) {
  if (!r.report.is_object() || !r.report.contains("forest")) return r.ok ? "?" : "FAIL (no report)";
  return r.report["forest"]["verdict"].get<std::string>();
}

void row(const std::string& label, std::size_t objects, const Run& r) {
  std::size_t triangles = 0;
  if (r.report.is_object() && r.report.contains("summary")) triangles = r.report["summary"]["triangles"].get<std::size_t>();
  std::printf("| %s | %zu | %zu | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.3f | %s |\n", label.c_str(), objects,
              triangles, stage(r, "curation"), stage(r, "tile"), stage(r, "separation"), stage(r, "certify"),
              stage(r, "forest_certificate"), r.wall, r.peak_gib, verdict(r).c_str());
  std::fflush(stdout);
}

void header(const char* what) {
  std::printf("\n| %s | objects | triangles | curate (s) | tile (core-s) | separate (s) | certify objects (core-s) | "
              "forest certificate (s) | wall (s) | peak (GiB) | forest |\n|---|---|---|---|---|---|---|---|---|---|---|\n",
              what);
}

fs::path phantom_series(const fs::path& dir, int sections, int axons, double field) {
  um::PhantomOptions o;
  o.sections = sections;
  o.axons = axons;
  o.field_size = field;
  o.overlap_pairs = std::max(1, axons / 2);
  um::Progress p;
  const um::Series s = um::generate_phantom(o);
  fs::create_directories(dir);
  um::write_reconstruct(s, dir, "phantom", p);
  return dir / "phantom.ser";
}

std::size_t objects_of(const Run& r) {
  return r.report.is_object() && r.report.contains("summary") ? r.report["summary"]["objects"].get<std::size_t>() : 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string cli = "build/src/ultramesh-cli";
  fs::path work = "/tmp/um_scaling";
  std::vector<std::string> series;
  int block_slabs = 16;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--cli" && i + 1 < argc) cli = argv[++i];
    else if (a == "--block-slabs" && i + 1 < argc) block_slabs = std::stoi(argv[++i]);
    else if (a == "--work" && i + 1 < argc) work = argv[++i];
    else if (a == "--series" && i + 1 < argc) series.push_back(argv[++i]);
    else {
      std::cerr << "usage: bench_scaling [--cli PATH] [--work DIR] [--block-slabs N] [--series SERIES]...\n";
      return 2;
    }
  }
  if (!fs::exists(cli)) {
    std::cerr << "bench_scaling: " << cli << " not found; build first or pass --cli\n";
    return 2;
  }
  cli = fs::absolute(cli).string();
  // blocks 0: the whole series at once; ranks > 0: under mpirun with --mpi.
  auto reconstruct = [&](const fs::path& in, const fs::path& out, int threads, int blocks = 0, int ranks = 0) {
    fs::remove_all(out);
    std::vector<std::string> argv;
    if (ranks > 0)
      argv = {"/usr/bin/mpirun", "--allow-run-as-root", "--oversubscribe", "-n", std::to_string(ranks)};
    for (const std::string& a : {cli, std::string("-q"), std::string("reconstruct"), in.string(), std::string("-o"),
                                 out.string(), std::string("--curate"), std::string("--separate"),
                                 std::string("--delta"), std::string("0.01"), std::string("--threads"),
                                 std::to_string(threads)})
      argv.push_back(a);
    if (blocks > 0) {
      argv.push_back("--block-slabs");
      argv.push_back(std::to_string(blocks));
    } else {
      argv.push_back("--single-file");
    }
    if (ranks > 0) argv.push_back("--mpi");
    return run(argv, out);
  };
  const bool have_mpi = fs::exists("/usr/bin/mpirun");
  std::printf("forest pipeline (delta 0.01, curated 1.5 delta apart), %u hardware threads\n",
              std::thread::hardware_concurrency());

  header("sections");
  for (int n : {50, 100, 200, 400}) {
    const fs::path s = phantom_series(work / ("sections_" + std::to_string(n)), n, 8, 3.0);
    const Run r = reconstruct(s, work / ("out_sections_" + std::to_string(n)), 0);
    row(std::to_string(n), objects_of(r), r);
  }
  header(("sections, blocks of " + std::to_string(block_slabs) + " slabs").c_str());
  for (int n : {50, 100, 200, 400}) {
    const Run r = reconstruct(work / ("sections_" + std::to_string(n)) / "phantom.ser",
                              work / ("out_blocks_" + std::to_string(n)), 0, block_slabs);
    row(std::to_string(n), objects_of(r), r);
  }
  header("axons (100 sections)");
  for (int a : {8, 16, 32, 64}) {
    const double field = 3.0 * std::sqrt(a / 8.0);
    const fs::path s = phantom_series(work / ("axons_" + std::to_string(a)), 100, a, field);
    const Run r = reconstruct(s, work / ("out_axons_" + std::to_string(a)), 0);
    row(std::to_string(a) + " in " + std::to_string(field).substr(0, 4) + " µm", objects_of(r), r);
  }
  std::vector<std::pair<std::string, fs::path>> inputs = {{"phantom 200 sections", work / "sections_200" / "phantom.ser"}};
  for (const std::string& s : series) inputs.push_back({fs::path(s).filename().string(), s});
  for (const auto& [label, path] : inputs) {
    header(("threads: " + label).c_str());
    for (int t : {1, 2, 4}) {
      const Run r = reconstruct(path, work / ("out_threads_" + std::to_string(t)), t);
      row(std::to_string(t), objects_of(r), r);
    }
    header(("threads, blocks of " + std::to_string(block_slabs) + " slabs: " + label).c_str());
    for (int t : {1, 2, 4}) {
      const Run r = reconstruct(path, work / ("out_block_threads_" + std::to_string(t)), t, block_slabs);
      row(std::to_string(t), objects_of(r), r);
    }
    if (!have_mpi) continue;
    header(("MPI ranks of 1 thread, blocks of " + std::to_string(block_slabs) + " slabs: " + label).c_str());
    for (int n : {1, 2, 4}) {
      const Run r = reconstruct(path, work / ("out_ranks_" + std::to_string(n)), 1, block_slabs, n);
      row(std::to_string(n), objects_of(r), r);
    }
  }
  return 0;
}
