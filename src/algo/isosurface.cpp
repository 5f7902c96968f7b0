#include "algo/isosurface.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "algo/detail/kuhn.h"
#include "algo/detail/union_find.h"
#include "core/errors.h"
#include "core/parallel.h"

namespace um {
namespace {

using detail::kKuhnTets;
constexpr const auto& kTets = kKuhnTets;

struct TetCase {
  int count = 0;                                    // triangles: 0, 1 or 2
  std::array<std::array<std::array<int, 2>, 3>, 2> tri{};  // per triangle, per vertex: the tet's edge (local a < b)
};

/// For each tetrahedron and each set of its corners below the isovalue, the triangles, oriented
/// with normals towards the corners above. Orientation is read off the unit cube with crossings
/// at the edges' midpoints: it does not change as the crossings move inside the edges.
struct CaseTable {
  std::array<std::array<TetCase, 16>, 6> cases;
  CaseTable() {
    auto corner = [](int c) { return Vec3{double(c & 1), double((c >> 1) & 1), double((c >> 2) & 1)}; };
    for (int t = 0; t < 6; ++t)
      for (int mask = 1; mask < 15; ++mask) {
        std::vector<int> in, out;
        for (int v = 0; v < 4; ++v) ((mask >> v) & 1 ? in : out).push_back(v);
        std::vector<std::array<std::array<int, 2>, 3>> tris;
        auto e = [](int a, int b) { return std::array<int, 2>{std::min(a, b), std::max(a, b)}; };
        if (in.size() == 1) tris.push_back({e(in[0], out[0]), e(in[0], out[1]), e(in[0], out[2])});
        else if (in.size() == 3) tris.push_back({e(out[0], in[0]), e(out[0], in[1]), e(out[0], in[2])});
        else {
          const auto ac = e(in[0], out[0]), ad = e(in[0], out[1]), bd = e(in[1], out[1]), bc = e(in[1], out[0]);
          tris.push_back({ac, ad, bd});
          tris.push_back({ac, bd, bc});
        }
        Vec3 cin, cout;
        for (int v : in) cin = cin + (1.0 / in.size()) * corner(kTets[t][v]);
        for (int v : out) cout = cout + (1.0 / out.size()) * corner(kTets[t][v]);
        TetCase& tc = cases[t][mask];
        tc.count = static_cast<int>(tris.size());
        for (std::size_t i = 0; i < tris.size(); ++i) {
          auto mid = [&](const std::array<int, 2>& ed) {
            return 0.5 * (corner(kTets[t][ed[0]]) + corner(kTets[t][ed[1]]));
          };
          const Vec3 n = cross(mid(tris[i][1]) - mid(tris[i][0]), mid(tris[i][2]) - mid(tris[i][0]));
          if (dot(n, cout - cin) < 0) std::swap(tris[i][1], tris[i][2]);
          tc.tri[i] = tris[i];
        }
      }
  }
};

const CaseTable& case_table() {
  static const CaseTable table;
  return table;
}

constexpr double kMinEdgeFraction = 1e-4;
constexpr float kAbove = std::numeric_limits<float>::infinity();

struct LayerVertices {
  std::vector<std::uint64_t> keys;  // (I + Ex J) * 8 + direction, increasing
  std::vector<Vec3> points;
  std::vector<char> capped;
  std::uint32_t first = 0;          // global index of the first
};

}  // namespace

Isosurface extract_isosurface(const ScalarVolume& volume, const IsosurfaceOptions& options, Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const int nx = volume.dims[0], ny = volume.dims[1], nz = volume.dims[2];
  if (nx < 2 || ny < 2 || nz < 2 || volume.values.size() != volume.num_samples())
    throw InvalidInput(volume.source, 0,
                       "a volume of " + std::to_string(nx) + " x " + std::to_string(ny) + " x " + std::to_string(nz) +
                           " samples has no cells to contour",
                       "give a volume with at least 2 samples along each axis");
  const float iso = static_cast<float>(options.value);
  const int pad = options.close_at_boundary ? 1 : 0;
  const int ex = nx + 2 * pad, ey = ny + 2 * pad, ez = nz + 2 * pad;
  const CaseTable& table = case_table();

  // Row ranges over the padded grid (virtual rows are all above).
  progress.begin_stage("isosurface: row ranges", 0.1);
  const std::size_t erows = static_cast<std::size_t>(ey) * ez;
  std::vector<float> row_min(erows, kAbove), row_max(erows, kAbove);
  parallel_for(static_cast<std::size_t>(nz), options.threads, [&](std::size_t k) {
    for (int j = 0; j < ny; ++j) {
      const float* row = volume.values.data() + volume.index(0, j, static_cast<int>(k));
      const auto [lo, hi] = std::minmax_element(row, row + nx);
      const std::size_t r = static_cast<std::size_t>(j + pad) + static_cast<std::size_t>(ey) * (k + pad);
      row_min[r] = *lo;
      row_max[r] = pad ? kAbove : *hi;
    }
  }, progress);
  auto erow = [&](int J, int K) { return static_cast<std::size_t>(J) + static_cast<std::size_t>(ey) * K; };
  // Whether rows a and b together have samples on both sides.
  auto straddles = [&](std::size_t a, std::size_t b) {
    return std::min(row_min[a], row_min[b]) < iso && std::max(row_max[a], row_max[b]) >= iso;
  };
  auto load_row = [&](int J, int K, std::vector<float>& buf) {
    buf.assign(static_cast<std::size_t>(ex), kAbove);
    const int j = J - pad, k = K - pad;
    if (j < 0 || j >= ny || k < 0 || k >= nz) return;
    const float* row = volume.values.data() + volume.index(0, j, k);
    std::copy(row, row + nx, buf.begin() + pad);
  };
  auto position = [&](int I, int J, int K) {
    return Vec3{volume.origin.x + (I - pad) * volume.spacing.x, volume.origin.y + (J - pad) * volume.spacing.y,
                volume.origin.z + (K - pad) * volume.spacing.z};
  };

  // Vertices: one per lattice edge whose ends lie on both sides, owned by its lower end's layer.
  progress.begin_stage("isosurface: vertices", 0.4);
  std::vector<LayerVertices> layers(static_cast<std::size_t>(ez));
  parallel_for(static_cast<std::size_t>(ez), options.threads, [&](std::size_t kk) {
    progress.throw_if_cancelled();
    const int K = static_cast<int>(kk);
    LayerVertices& L = layers[kk];
    std::array<std::vector<float>, 4> rows;  // (J, K), (J+1, K), (J, K+1), (J+1, K+1)
    for (int J = 0; J < ey; ++J) {
      bool any = false;
      for (int m = 1; m < 8 && !any; ++m) {
        const int dj = (m >> 1) & 1, dk = (m >> 2) & 1;
        if (J + dj >= ey || K + dk >= ez) continue;
        any = straddles(erow(J, K), erow(J + dj, K + dk));
      }
      if (!any) continue;
      for (int q = 0; q < 4; ++q) {
        const int J2 = J + (q & 1), K2 = K + (q >> 1);
        if (J2 < ey && K2 < ez) load_row(J2, K2, rows[q]);
        else rows[q].assign(static_cast<std::size_t>(ex), kAbove);
      }
      for (int I = 0; I < ex; ++I) {
        const float f0 = rows[0][I];
        const bool below0 = f0 < iso;
        for (int m = 1; m < 8; ++m) {
          const int di = m & 1, dj = (m >> 1) & 1, dk = (m >> 2) & 1;
          if (I + di >= ex || J + dj >= ey || K + dk >= ez) continue;
          const float f1 = rows[dj + 2 * dk][I + di];
          if ((f1 < iso) == below0) continue;
          double t = (static_cast<double>(iso) - f0) / (static_cast<double>(f1) - f0);
          if (!std::isfinite(t)) t = std::isinf(f1) ? 0 : 1;  // towards a virtual sample: at the real one
          t = std::clamp(t, kMinEdgeFraction, 1 - kMinEdgeFraction);
          const Vec3 a = position(I, J, K), b = position(I + di, J + dj, K + dk);
          L.keys.push_back((static_cast<std::uint64_t>(I) + static_cast<std::uint64_t>(ex) * J) * 8 + m);
          L.points.push_back(a + t * (b - a));
          L.capped.push_back(std::isinf(f0) || std::isinf(f1));
        }
      }
    }
  }, progress);
  Isosurface out;
  std::uint32_t total = 0;
  for (auto& L : layers) {
    L.first = total;
    total += static_cast<std::uint32_t>(L.points.size());
  }
  std::vector<char> capped;
  capped.reserve(total);
  auto& positions = out.mesh.positions();
  positions.reserve(total);
  for (auto& L : layers) {
    positions.insert(positions.end(), L.points.begin(), L.points.end());
    capped.insert(capped.end(), L.capped.begin(), L.capped.end());
    std::vector<Vec3>().swap(L.points);
    std::vector<char>().swap(L.capped);
  }

  // Triangles, per layer of cubes.
  progress.begin_stage("isosurface: triangles", 0.5);
  std::vector<std::vector<SurfaceMesh::Triangle>> layer_tris(static_cast<std::size_t>(std::max(0, ez - 1)));
  parallel_for(layer_tris.size(), options.threads, [&](std::size_t kk) {
    progress.throw_if_cancelled();
    const int K = static_cast<int>(kk);
    std::array<std::vector<float>, 4> rows;
    auto& tris = layer_tris[kk];
    for (int J = 0; J + 1 < ey; ++J) {
      const std::size_t r[4] = {erow(J, K), erow(J + 1, K), erow(J, K + 1), erow(J + 1, K + 1)};
      const float lo = std::min({row_min[r[0]], row_min[r[1]], row_min[r[2]], row_min[r[3]]});
      const float hi = std::max({row_max[r[0]], row_max[r[1]], row_max[r[2]], row_max[r[3]]});
      if (!(lo < iso && hi >= iso)) continue;
      for (int q = 0; q < 4; ++q) load_row(J + (q & 1), K + (q >> 1), rows[q]);
      for (int I = 0; I + 1 < ex; ++I) {
        float f[8];
        int cube_mask = 0;
        for (int c = 0; c < 8; ++c) {
          f[c] = rows[((c >> 1) & 1) + 2 * ((c >> 2) & 1)][I + (c & 1)];
          if (f[c] < iso) cube_mask |= 1 << c;
        }
        if (cube_mask == 0 || cube_mask == 255) continue;
        auto vertex_of = [&](int ca, int cb) {
          const int m = ca ^ cb;
          const int Iu = I + (ca & 1), Ju = J + ((ca >> 1) & 1), Ku = K + ((ca >> 2) & 1);
          const LayerVertices& L = layers[static_cast<std::size_t>(Ku)];
          const std::uint64_t key = (static_cast<std::uint64_t>(Iu) + static_cast<std::uint64_t>(ex) * Ju) * 8 + m;
          const auto it = std::lower_bound(L.keys.begin(), L.keys.end(), key);
          return L.first + static_cast<std::uint32_t>(it - L.keys.begin());
        };
        for (int t = 0; t < 6; ++t) {
          int mask = 0;
          for (int v = 0; v < 4; ++v)
            if ((cube_mask >> kTets[t][v]) & 1) mask |= 1 << v;
          const TetCase& tc = table.cases[t][mask];
          for (int n = 0; n < tc.count; ++n) {
            SurfaceMesh::Triangle tri;
            for (int v = 0; v < 3; ++v) tri[v] = vertex_of(kTets[t][tc.tri[n][v][0]], kTets[t][tc.tri[n][v][1]]);
            tris.push_back(tri);
          }
        }
      }
    }
  }, progress);
  layers.clear();
  for (const auto& tl : layer_tris)
    for (const auto& t : tl) {
      out.mesh.add_triangle(t[0], t[1], t[2]);
      if (capped[t[0]] || capped[t[1]] || capped[t[2]]) ++out.capped_triangles;
    }

  // Components, area, volume.
  detail::UnionFind uf(out.mesh.num_vertices());
  for (const auto& t : out.mesh.triangles()) {
    uf.unite(t[0], t[1]);
    uf.unite(t[0], t[2]);
  }
  std::vector<std::uint32_t> id(out.mesh.num_vertices(), UINT32_MAX);
  out.component_of_triangle.reserve(out.mesh.num_triangles());
  for (const auto& t : out.mesh.triangles()) {
    std::uint32_t& c = id[uf.find(t[0])];
    if (c == UINT32_MAX) c = static_cast<std::uint32_t>(out.components++);
    out.component_of_triangle.push_back(c);
  }
  out.area = out.mesh.area();
  out.volume = out.mesh.signed_volume();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace um
