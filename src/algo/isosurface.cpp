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

/// The six tetrahedra's triangles gathered per cube: for each of the 256 sets of corners below
/// the isovalue, the triangles as three cube edges (lower corner, higher corner), in tetrahedron
/// order. One lookup per cube instead of six.
struct CubeTable {
  std::array<std::vector<std::array<std::array<std::uint8_t, 2>, 3>>, 256> triangles;
  CubeTable() {
    const CaseTable& t = case_table();
    for (int cube = 0; cube < 256; ++cube)
      for (int k = 0; k < 6; ++k) {
        int mask = 0;
        for (int v = 0; v < 4; ++v)
          if ((cube >> kTets[k][v]) & 1) mask |= 1 << v;
        const TetCase& tc = t.cases[k][mask];
        for (int n = 0; n < tc.count; ++n) {
          std::array<std::array<std::uint8_t, 2>, 3> tri;
          for (int v = 0; v < 3; ++v)
            tri[v] = {static_cast<std::uint8_t>(kTets[k][tc.tri[n][v][0]]),
                      static_cast<std::uint8_t>(kTets[k][tc.tri[n][v][1]])};
          triangles[cube].push_back(tri);
        }
      }
  }
};

const CubeTable& cube_table() {
  static const CubeTable table;
  return table;
}

constexpr double kMinEdgeFraction = 1e-4;
constexpr float kAbove = std::numeric_limits<float>::infinity();

struct LayerVertices {
  std::vector<std::uint64_t> keys;  // (I + Ex J) * 8 + direction, increasing
  std::vector<Vec3> points;
  std::vector<char> capped;
  std::vector<std::uint64_t> edge;  // with vertex_samples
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
  const CubeTable& cubes = cube_table();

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
  // The four rows around a cube row, (J, K), (J+1, K), (J, K+1), (J+1, K+1), padded with
  // virtual samples; moving to J+1 reuses two of them.
  auto load_row = [&](int J, int K, std::vector<float>& buf) {
    buf.resize(static_cast<std::size_t>(ex));
    const int j = J - pad, k = K - pad;
    if (j < 0 || j >= ny || k < 0 || k >= nz) {
      std::fill(buf.begin(), buf.end(), kAbove);
      return;
    }
    const float* row = volume.values.data() + volume.index(0, j, k);
    std::copy(row, row + nx, buf.begin() + pad);
    if (pad) buf.front() = buf.back() = kAbove;
  };
  struct RowWindow {
    std::array<std::vector<float>, 4> rows;
    std::array<std::vector<std::uint8_t>, 4> below;  // 1 where the sample is below the isovalue; one spare at the end
    int J = -2;
  };
  auto classify = [&](const std::vector<float>& row, std::vector<std::uint8_t>& b) {
    b.resize(row.size() + 1);
    for (std::size_t i = 0; i < row.size(); ++i) b[i] = row[i] < iso;
    b.back() = 0;
  };
  auto move_window = [&](RowWindow& w, int J, int K) {
    if (J == w.J + 1) {
      std::swap(w.rows[0], w.rows[1]);
      std::swap(w.rows[2], w.rows[3]);
      std::swap(w.below[0], w.below[1]);
      std::swap(w.below[2], w.below[3]);
      for (int q : {1, 3}) {
        load_row(J + 1, K + (q >> 1), w.rows[q]);
        classify(w.rows[q], w.below[q]);
      }
    } else {
      for (int q = 0; q < 4; ++q) {
        load_row(J + (q & 1), K + (q >> 1), w.rows[q]);
        classify(w.rows[q], w.below[q]);
      }
    }
    w.J = J;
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
    RowWindow window;
    const auto& rows = window.rows;
    for (int J = 0; J < ey; ++J) {
      bool any = false;
      for (int m = 1; m < 8 && !any; ++m) {
        const int dj = (m >> 1) & 1, dk = (m >> 2) & 1;
        if (J + dj >= ey || K + dk >= ez) continue;
        any = straddles(erow(J, K), erow(J + dj, K + dk));
      }
      if (!any) continue;
      move_window(window, J, K);
      // Directions that leave the grid along y or z on this row.
      unsigned allowed = 0xFE;
      for (int m = 1; m < 8; ++m)
        if (J + ((m >> 1) & 1) >= ey || K + ((m >> 2) & 1) >= ez) allowed &= ~(1u << m);
      const std::uint8_t* b[4] = {window.below[0].data(), window.below[1].data(), window.below[2].data(),
                                  window.below[3].data()};
      for (int I = 0; I < ex; ++I) {
        const unsigned s0 = b[0][I];
        // Bit m set where the edge in direction m joins samples on both sides (branch free).
        unsigned crossing = ((s0 ^ b[0][I + 1]) << 1) | ((s0 ^ b[1][I]) << 2) | ((s0 ^ b[1][I + 1]) << 3) |
                            ((s0 ^ b[2][I]) << 4) | ((s0 ^ b[2][I + 1]) << 5) | ((s0 ^ b[3][I]) << 6) |
                            ((s0 ^ b[3][I + 1]) << 7);
        crossing &= I + 1 < ex ? allowed : allowed & 0x54;  // 0x54: directions 2, 4, 6 (no x step)
        if (!crossing) continue;
        const float f0 = rows[0][I];
        for (; crossing; crossing &= crossing - 1) {
          const int m = __builtin_ctz(crossing);
          const int di = m & 1, dj = (m >> 1) & 1, dk = (m >> 2) & 1;
          const float f1 = rows[dj + 2 * dk][I + di];
          double t = (static_cast<double>(iso) - f0) / (static_cast<double>(f1) - f0);
          if (!std::isfinite(t)) t = std::isinf(f1) ? 0 : 1;  // towards a virtual sample: at the real one
          t = std::clamp(t, kMinEdgeFraction, 1 - kMinEdgeFraction);
          const Vec3 a = position(I, J, K), c = position(I + di, J + dj, K + dk);
          L.keys.push_back((static_cast<std::uint64_t>(I) + static_cast<std::uint64_t>(ex) * J) * 8 + m);
          L.points.push_back(a + t * (c - a));
          L.capped.push_back(std::isinf(f0) || std::isinf(f1));
          if (options.vertex_samples) {
            const int i0 = I - pad, j0 = J - pad, k0 = K - pad, i1 = i0 + di, j1 = j0 + dj, k1 = k0 + dk;
            const bool real = i0 >= 0 && j0 >= 0 && k0 >= 0 && i1 < nx && j1 < ny && k1 < nz;
            if (!real) {
              L.edge.push_back(UINT64_MAX);
            } else {
              const std::uint64_t n0 = volume.index(i0, j0, k0), n1 = volume.index(i1, j1, k1);
              L.edge.push_back(f0 < iso ? (n0 << 32) | n1 : (n1 << 32) | n0);
            }
          }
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
  if (options.vertex_samples) out.vertex_edge.reserve(total);
  for (auto& L : layers) {
    positions.insert(positions.end(), L.points.begin(), L.points.end());
    capped.insert(capped.end(), L.capped.begin(), L.capped.end());
    out.vertex_edge.insert(out.vertex_edge.end(), L.edge.begin(), L.edge.end());
    std::vector<std::uint64_t>().swap(L.edge);
    std::vector<Vec3>().swap(L.points);
    std::vector<char>().swap(L.capped);
  }

  // Triangles, per layer of cubes. Each thread scatters the two vertex layers it reads into
  // dense tables (edge key -> vertex), and clears them after.
  progress.begin_stage("isosurface: triangles", 0.5);
  std::vector<std::vector<SurfaceMesh::Triangle>> layer_tris(static_cast<std::size_t>(std::max(0, ez - 1)));
  struct LayerSums {
    double area = 0, volume = 0;  // volume: six times the signed volume about the grid's origin
    std::size_t capped = 0;
  };
  std::vector<LayerSums> sums(layer_tris.size());
  const Vec3 vol_origin = volume.origin;
  const std::size_t table_size = static_cast<std::size_t>(ex) * ey * 8;
  // Dense tables up to options.max_table_bytes each; wider slices search the layer's sorted keys.
  const bool dense = table_size * sizeof(std::uint32_t) <= options.max_table_bytes;
  // Layers go out in contiguous blocks (4 per thread, for balance), so a block's consecutive
  // layers share their tables; a block's tables live while it runs.
  const std::size_t threads = parallel_threads(layer_tris.size(), options.threads);
  const std::size_t blocks = std::min(layer_tris.size(), 4 * threads);
  parallel_for(blocks, threads, [&](std::size_t block) {
    std::array<std::vector<std::uint32_t>, 2> table2;
    if (dense)
      for (auto& t : table2) t.assign(table_size, UINT32_MAX);
    RowWindow window;
    const std::size_t per = (layer_tris.size() + blocks - 1) / blocks;
    const std::size_t k_begin = block * per, k_end = std::min(layer_tris.size(), k_begin + per);
    // Stale entries of the layer a table held before are never read: only crossing edges are
    // looked up, and the layer now in the table has written each of its own.
    auto scatter = [&](std::size_t K, std::vector<std::uint32_t>& t, bool set) {
      if (!dense) return;
      const LayerVertices& L = layers[K];
      for (std::size_t q = 0; q < L.keys.size(); ++q) t[L.keys[q]] = set ? L.first + static_cast<std::uint32_t>(q) : UINT32_MAX;
    };
    for (std::size_t kk = k_begin; kk < k_end; ++kk) {
      progress.throw_if_cancelled();
      const int K = static_cast<int>(kk);
      // table2[kk % 2] holds layer kk, table2[(kk + 1) % 2] layer kk + 1.
      auto& low = table2[kk % 2];
      auto& high = table2[(kk + 1) % 2];
      if (kk == k_begin) scatter(kk, low, true);
      scatter(kk + 1, high, true);
      auto& tris = layer_tris[kk];
      for (int J = 0; J + 1 < ey; ++J) {
        const std::size_t r[4] = {erow(J, K), erow(J + 1, K), erow(J, K + 1), erow(J + 1, K + 1)};
        const float lo = std::min({row_min[r[0]], row_min[r[1]], row_min[r[2]], row_min[r[3]]});
        const float hi = std::max({row_max[r[0]], row_max[r[1]], row_max[r[2]], row_max[r[3]]});
        if (!(lo < iso && hi >= iso)) continue;
        move_window(window, J, K);
        const std::uint8_t* b[4] = {window.below[0].data(), window.below[1].data(), window.below[2].data(),
                                    window.below[3].data()};
        for (int I = 0; I + 1 < ex; ++I) {
          const int cube_mask = b[0][I] | b[0][I + 1] << 1 | b[1][I] << 2 | b[1][I + 1] << 3 | b[2][I] << 4 |
                                b[2][I + 1] << 5 | b[3][I] << 6 | b[3][I + 1] << 7;
          if (cube_mask == 0 || cube_mask == 255) continue;
          auto vertex_of = [&](int ca, int cb) {
            const std::uint64_t key =
                (static_cast<std::uint64_t>(I + (ca & 1)) + static_cast<std::uint64_t>(ex) * (J + ((ca >> 1) & 1))) * 8 +
                (ca ^ cb);
            if (dense) return ((ca >> 2) & 1 ? high : low)[key];
            const LayerVertices& L = layers[kk + ((ca >> 2) & 1)];
            return L.first + static_cast<std::uint32_t>(std::lower_bound(L.keys.begin(), L.keys.end(), key) - L.keys.begin());
          };
          for (const auto& edges : cubes.triangles[cube_mask]) {
            {
              SurfaceMesh::Triangle tri;
              for (int v = 0; v < 3; ++v) tri[v] = vertex_of(edges[v][0], edges[v][1]);
              tris.push_back(tri);
              const Vec3 a = positions[tri[0]] - vol_origin, b = positions[tri[1]] - vol_origin,
                         c = positions[tri[2]] - vol_origin;
              sums[kk].area += 0.5 * norm(cross(b - a, c - a));
              sums[kk].volume += dot(a, cross(b, c));
              sums[kk].capped += capped[tri[0]] || capped[tri[1]] || capped[tri[2]];
            }
          }
        }
      }
    }
  }, progress);
  layers.clear();
  std::size_t total_tris = 0;
  for (const auto& tl : layer_tris) total_tris += tl.size();
  out.mesh.reserve(0, total_tris);
  for (std::size_t kk = 0; kk < layer_tris.size(); ++kk) {  // in layer order: the sums do not depend on the threads
    auto& tl = layer_tris[kk];
    out.mesh.add_triangles(tl.data(), tl.data() + tl.size());
    std::vector<SurfaceMesh::Triangle>().swap(tl);
    out.area += sums[kk].area;
    out.volume += sums[kk].volume / 6;
    out.capped_triangles += sums[kk].capped;
  }

  if (options.components) {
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
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace um
