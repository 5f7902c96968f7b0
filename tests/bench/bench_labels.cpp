// Label-volume benchmark: builds a 512 x 512 x 512 uint16 NRRD (raw and gzip) by tiling the
// pinky40 cutout (256 x 256 x 64) 2 x 2 x 8 times with distinct label ids per tile, so the volume
// holds thousands of labels with real shapes, then reads it with read_label_volume.
//
// usage: bench_labels [WORK_DIR]   (default /tmp/ultramesh_bench_labels; the files are ~256 MiB)
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <set>
#include <vector>

#include "io/readers.h"

namespace fs = std::filesystem;

static double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

static long peak_rss_mib() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atol(line.c_str() + 6) / 1024;
  return 0;
}

int main(int argc, char** argv) {
  const fs::path work = argc > 1 ? fs::path(argv[1]) : fs::path("/tmp/ultramesh_bench_labels");
  const fs::path src = fs::path(ULTRAMESH_SHARED_DATA) /
                       "labels/pinky40_cutout/connectomics_cutout_z0-63_y128-383_x128-383_u16_zyx.raw";
  if (!fs::exists(src)) {
    std::fprintf(stderr, "pinky40 cutout not found at %s\n", src.string().c_str());
    return 1;
  }
  // 1. The pinky40 cutout itself, against scikit-image's find_contours per label and slice (what a
  //    Python user would script), when /usr/bin/python3 has skimage (Debian python3-skimage).
  {
    const fs::path nhdr = fs::path(src).replace_extension(".nhdr");
    std::vector<double> times;
    um::SeriesStats st;
    for (int r = 0; r < 5; ++r) {
      um::Progress progress;
      const double t0 = now();
      um::Series s = um::read_label_volume(nhdr, {}, progress);
      times.push_back(now() - t0);
      st = um::compute_stats(s);
    }
    std::sort(times.begin(), times.end());
    std::printf("pinky40 cutout 256 x 256 x 64: Ultramesh %.3f s (median of 5), %zu labels, %zu contours\n",
                times[2], st.objects, st.contours);
    const std::string script = std::string(ULTRAMESH_SOURCE_DIR) + "/tests/bench/skimage_contours.py";
    const std::string cmd = "/usr/bin/python3 -c 'import skimage' 2>/dev/null && /usr/bin/python3 '" + script + "' '" + src.string() + "'";
    const double t0 = now();
    if (std::system(cmd.c_str()) == 0) {
      const double t = now() - t0;
      std::printf("scikit-image find_contours (whole run incl. interpreter start): %.2f s, ratio %.1fx\n\n", t, t / times[2]);
    } else {
      std::printf("scikit-image not available: no comparison\n\n");
    }
  }
  fs::create_directories(work);
  const int sx = 256, sy = 256, sz = 64, nx = 512, ny = 512, nz = 512;
  std::vector<std::uint16_t> cut(static_cast<std::size_t>(sx) * sy * sz);
  std::ifstream(src, std::ios::binary).read(reinterpret_cast<char*>(cut.data()), cut.size() * 2);
  std::uint16_t max_label = 0;
  for (auto v : cut) max_label = std::max(max_label, v);

  const fs::path raw = work / "big.raw", nhdr = work / "big.nhdr", gz = work / "big_gz.nrrd";
  std::set<std::uint32_t> labels;
  {
    std::ofstream out(raw, std::ios::binary);
    gzFile g = gzopen(gz.string().c_str(), "wb1");
    const std::string header = "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 512 512 512\nspacings: 32 32 40\n"
                               "space units: \"nm\" \"nm\" \"nm\"\nendian: little\nencoding: gzip\n\n";
    std::ofstream(gz.string() + ".hdr") << header;
    std::vector<std::uint16_t> slice(static_cast<std::size_t>(nx) * ny);
    for (int z = 0; z < nz; ++z) {
      const int tz = z / sz, lz = z % sz;
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
          const int tile = tz * 4 + (y / sy) * 2 + (x / sx);
          const std::uint16_t v = cut[(static_cast<std::size_t>(lz) * sy + y % sy) * sx + x % sx];
          const std::uint16_t id = v ? static_cast<std::uint16_t>(v + tile * max_label) : 0;
          slice[static_cast<std::size_t>(y) * nx + x] = id;
          if (id) labels.insert(id);
        }
      out.write(reinterpret_cast<const char*>(slice.data()), slice.size() * 2);
      gzwrite(g, slice.data(), static_cast<unsigned>(slice.size() * 2));
    }
    gzclose(g);
    std::ofstream(nhdr) << "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 512 512 512\nspacings: 32 32 40\n"
                           "space units: \"nm\" \"nm\" \"nm\"\nendian: little\nencoding: raw\ndata file: big.raw\n";
  }
  // Attached gzip: header then the gzip stream.
  {
    std::ifstream h(gz.string() + ".hdr", std::ios::binary), d(gz, std::ios::binary);
    const fs::path attached = work / "big_attached_gz.nrrd";
    std::ofstream o(attached, std::ios::binary);
    o << h.rdbuf() << d.rdbuf();
  }
  std::printf("volume 512 x 512 x 512 uint16, %zu labels\n\n", labels.size());
  std::printf("| file | encoding | read (s) | sections | objects | contours | points |\n|---|---|---|---|---|---|---|\n");
  for (const auto& [file, enc] : {std::pair<fs::path, const char*>{nhdr, "raw, detached"},
                                  {work / "big_attached_gz.nrrd", "gzip, attached"}}) {
    um::Progress progress;
    const double t0 = now();
    um::Series s = um::read_label_volume(file, {}, progress);
    const double t = now() - t0;
    const um::SeriesStats st = um::compute_stats(s);
    std::printf("| %s | %s | %.2f | %zu | %zu | %zu | %zu |\n", file.filename().string().c_str(), enc, t,
                st.sections, st.objects, st.contours, st.points);
  }
  std::printf("\npeak RSS: %ld MiB\n", peak_rss_mib());
  return 0;
}
