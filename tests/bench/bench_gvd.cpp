// GVD benchmark (issue 9): the adaptive octree GVD on inputs equivalent to dissertation Table 5.1,
// against a uniform grid at the same finest cell size (the same exact closest points and the
// same wavefront, on every voxel), in the same run: time and memory. The grid runs only where
// it fits in --grid-budget-gb (default 4); elsewhere its memory is given as it would be.
//
// usage: bench_gvd [--grid-budget-gb G] [--no-grid]
// Inputs (from ../shared/data and generated; each reconstructed here where it is a series):
//  * Fig. 5.3 (4 objects, 65k triangles, depth 8): 4 neurites of the bundled phantom, as a
//    forest (curated and separated, delta 0.01);
//  * Fig. 5.11 (470 polygons, 5k edges, depth 24): 463 polygons of 11 edges, radii and gaps
//    over 4 and 7 orders of magnitude (2-D);
//  * Fig. 5.12 (35 objects, 1.5 M triangles, depth 8): the 36 objects of ben_scholl_model;
//  * Fig. 5.13 (11 neurites, 100k triangles, depth 24): the phantom's 10 objects as a forest,
//    max depth 24.
// Times are wall clock on this machine's cores (the octree's subtrees and closest points are
// computed on both).
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <queue>
#include <string>
#include <vector>

#include "../unit/gvd_inputs.h"
#include "algo/gvd.h"
#include "bench_common.h"
#include "io/readers.h"
#include "ops/reconstruct.h"

namespace fs = std::filesystem;
using namespace um;
using um::bench::now;
using um::bench::peak_rss_kb;

namespace {

std::vector<GvdMeshObject> forest(const fs::path& series, const std::string& regex, double delta) {
  Progress progress;
  const Series s = read_any(series, progress);
  ops::ReconstructOptions o = delta > 0 ? ops::forest_options(delta) : ops::ReconstructOptions{};
  o.objects_regex = regex;
  const auto r = ops::reconstruct(s, o, progress);
  std::vector<GvdMeshObject> out;
  for (const auto& obj : r.objects)
    if (obj.certified()) out.push_back({obj.name, obj.tiled.mesh});
  return out;
}

/// The uniform-grid route at the octree's finest cell size over the same root box: exact
/// closest points on the voxel corners of every voxel a triangle's box meets, then the same
/// wavefront over the 26-neighbourhood of every grid vertex. Returns seconds; `bytes` gets the
/// memory the grid's arrays take.
double uniform_grid(const std::vector<GvdMeshObject>& objects, Vec3 lo, double width, int depth, std::size_t& bytes,
                    std::size_t& labelled) {
  const long n = (1L << depth) + 1;  // grid vertices per axis
  const std::size_t count = static_cast<std::size_t>(n) * n * n;
  const double h = width / (n - 1);
  const double t0 = now();
  std::vector<float> dist2(count, std::numeric_limits<float>::infinity());
  std::vector<std::int32_t> point(count, -1);
  std::vector<Vec3> closest;
  std::vector<std::int32_t> label;
  auto at = [&](long i, long j, long k) { return (static_cast<std::size_t>(k) * n + j) * n + i; };
  auto pos = [&](long i, long j, long k) { return Vec3{lo.x + i * h, lo.y + j * h, lo.z + k * h}; };
  for (std::size_t o = 0; o < objects.size(); ++o) {
    const auto& m = objects[o].mesh;
    for (const auto& t : m.triangles()) {
      const Vec3 a = m.positions()[t[0]], b = m.positions()[t[1]], c = m.positions()[t[2]];
      long i0 = std::lround(std::floor((std::min({a.x, b.x, c.x}) - lo.x) / h)), i1 = std::lround(std::ceil((std::max({a.x, b.x, c.x}) - lo.x) / h));
      long j0 = std::lround(std::floor((std::min({a.y, b.y, c.y}) - lo.y) / h)), j1 = std::lround(std::ceil((std::max({a.y, b.y, c.y}) - lo.y) / h));
      long k0 = std::lround(std::floor((std::min({a.z, b.z, c.z}) - lo.z) / h)), k1 = std::lround(std::ceil((std::max({a.z, b.z, c.z}) - lo.z) / h));
      for (long k = std::max(0L, k0); k <= std::min(n - 1, k1); ++k)
        for (long j = std::max(0L, j0); j <= std::min(n - 1, j1); ++j)
          for (long i = std::max(0L, i0); i <= std::min(n - 1, i1); ++i) {
            const Vec3 p = pos(i, j, k);
            const Vec3 q = closest_point_on_triangle(p, a, b, c);
            const double d = dot(q - p, q - p);
            const std::size_t v = at(i, j, k);
            if (d < dist2[v]) {
              dist2[v] = static_cast<float>(d);
              point[v] = static_cast<std::int32_t>(closest.size());
              closest.push_back(q);
              label.push_back(static_cast<std::int32_t>(o));
            }
          }
    }
  }
  using Entry = std::pair<float, std::uint64_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> front;
  for (std::size_t v = 0; v < count; ++v)
    if (point[v] >= 0) front.push({dist2[v], v});
  while (!front.empty()) {
    const auto [d, v] = front.top();
    front.pop();
    if (d != dist2[v]) continue;
    const long i = static_cast<long>(v % n), j = static_cast<long>((v / n) % n), k = static_cast<long>(v / (n * n));
    const Vec3 c = closest[point[v]];
    for (long dk = -1; dk <= 1; ++dk)
      for (long dj = -1; dj <= 1; ++dj)
        for (long di = -1; di <= 1; ++di) {
          const long a = i + di, b = j + dj, e = k + dk;
          if (a < 0 || b < 0 || e < 0 || a >= n || b >= n || e >= n) continue;
          const std::size_t w = at(a, b, e);
          const Vec3 p = pos(a, b, e);
          const float dw = static_cast<float>(dot(c - p, c - p));
          if (dw < dist2[w]) dist2[w] = dw, point[w] = point[v], front.push({dw, w});
        }
  }
  labelled = 0;
  for (std::size_t v = 0; v < count; ++v) labelled += point[v] >= 0;
  bytes = count * (sizeof(float) + sizeof(std::int32_t)) + closest.size() * (sizeof(Vec3) + sizeof(std::int32_t));
  return now() - t0;
}

struct Row {
  std::string label;
  std::vector<GvdMeshObject> meshes;
  std::vector<GvdPolygonObject> polygons;
  int max_depth = 8;
  std::string table;  ///< the dissertation's figures for the row
};

}  // namespace

int main(int argc, char** argv) {
  double budget_gb = 4;
  bool grid = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--grid-budget-gb" && i + 1 < argc) budget_gb = std::atof(argv[++i]);
    else if (a == "--no-grid") grid = false;
  }
  const fs::path data = ULTRAMESH_SHARED_DATA;
  const fs::path phantom = fs::path(ULTRAMESH_SOURCE_DIR) / "sample_data/phantom/phantom.ser";
  std::vector<Row> rows;
  {
    Row r{"phantom forest, 4 neurites", forest(phantom, "^(d01|a01|a02|a03)$", 0.01), {}, 8, "4 obj, 65k tri, depth 8, 6k cells, 1.7 s"};
    rows.push_back(std::move(r));
  }
  {
    Row r{"463 polygons (2-D)", {}, test::scattered_polygons(21, 11), 28, "470 obj, 5k edges, depth 24, 158k cells, 2.0 s"};
    rows.push_back(std::move(r));
  }
  const fs::path scholl = data / "reconstruct/mesh_tools_misc/ben_scholl_model/ben_scholl_model.ser";
  if (fs::exists(scholl)) rows.push_back({"ben_scholl_model, 36 objects", forest(scholl, "", 0), {}, 8, "35 obj, 1.5M tri, depth 8, 1043k cells, 63 s"});
  rows.push_back({"phantom forest, 10 objects, depth 24", forest(phantom, "", 0.01), {}, 24, "11 obj, 100k tri, depth 24, 106k cells, 35 s"});

  std::printf("%-38s %7s %9s %6s %9s %9s %8s %8s %8s %8s %9s %5s | %-44s | %s\n", "input", "objects", "triangles", "depth",
              "leaves", "memMB", "octree_s", "dist_s", "refine_s", "surf_s", "total_s", "sep", "Table 5.1", "uniform grid");
  for (const Row& row : rows) {
    Progress progress;
    GvdOptions options;
    options.max_depth = row.max_depth;
    const double t0 = now();
    const GvdDiagram g = row.polygons.empty() ? GvdDiagram::of_meshes(row.meshes, options, progress)
                                              : GvdDiagram::of_polygons(row.polygons, options, progress);
    const double total = now() - t0;
    const GvdStatistics& st = g.statistics();
    std::size_t prims = 0;
    for (const auto& m : row.meshes) prims += m.mesh.num_triangles();
    for (const auto& p : row.polygons)
      for (const auto& ring : p.rings) prims += ring.size();
    std::string baseline = "-";
    if (grid && row.polygons.empty()) {
      // The same root box and finest cell: the leaves' union and the deepest leaf's size.
      Box3 box;
      double finest = std::numeric_limits<double>::infinity();
      for (const auto& l : g.leaves()) box.extend(l.lo), box.extend(l.hi), finest = std::min(finest, l.hi.x - l.lo.x);
      const double width = box.hi.x - box.lo.x;
      const int depth = static_cast<int>(std::lround(std::log2(width / finest)));
      const double vertices = std::pow(std::ldexp(1.0, depth) + 1, 3);
      const double need_gb = vertices * 8 / 1e9;
      char text[200];
      if (need_gb > budget_gb) {
        std::snprintf(text, sizeof text, "depth %d: %.3g voxels, >= %.3g GB (not run)", depth, vertices, need_gb);
      } else {
        std::size_t bytes = 0, labelled = 0;
        const double s = uniform_grid(row.meshes, box.lo, width, depth, bytes, labelled);
        std::snprintf(text, sizeof text, "depth %d: %.3g voxels, %.1f MB, %.2f s (octree %.1fx faster, %.0fx less memory)", depth,
                      vertices, bytes / 1048576.0, s, s / total, static_cast<double>(bytes) / st.memory_bytes);
      }
      baseline = text;
    }
    std::printf("%-38s %7zu %9zu %6d %9zu %9.1f %8.3f %8.3f %8.3f %8.3f %9.3f %5s | %-44s | %s\n", row.label.c_str(),
                g.object_names().size(), prims, st.depth_reached, st.leaves, st.memory_bytes / 1048576.0, st.seconds_octree,
                st.seconds_distance, st.seconds_refinement, st.seconds_surface, total, st.separated() ? "yes" : "NO",
                row.table.c_str(), baseline.c_str());
    std::fflush(stdout);
  }
  std::printf("peak resident memory of the whole run: %.0f MB\n", peak_rss_kb() / 1024.0);
}
