#pragma once
// Internal to um_algo: triangle adjacency of a closed, manifold, consistently oriented mesh.
#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "core/errors.h"
#include "algo/detail/union_find.h"
#include "model/surface_mesh.h"

namespace um::detail {

/// Per triangle, the triangle across each edge k (t[k] -> t[k+1]).
inline std::vector<std::array<std::uint32_t, 3>> triangle_neighbours(const SurfaceMesh& mesh) {
  const auto& tris = mesh.triangles();
  std::unordered_map<std::uint64_t, std::uint32_t> directed;
  directed.reserve(3 * tris.size());
  auto key = [](std::uint32_t a, std::uint32_t b) { return (static_cast<std::uint64_t>(a) << 32) | b; };
  for (std::uint32_t t = 0; t < tris.size(); ++t)
    for (int k = 0; k < 3; ++k)
      if (!directed.emplace(key(tris[t][k], tris[t][(k + 1) % 3]), t).second)
        throw InvalidInput("", 0, "the surface has a non-manifold or inconsistently oriented edge (triangle " +
                                      std::to_string(t) + ")",
                           "repair it first (ultramesh-cli repair)");
  std::vector<std::array<std::uint32_t, 3>> out(tris.size());
  for (std::uint32_t t = 0; t < tris.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const auto it = directed.find(key(tris[t][(k + 1) % 3], tris[t][k]));
      if (it == directed.end())
        throw InvalidInput("", 0, "the surface is not closed: edge " + std::to_string(tris[t][k]) + "-" +
                                      std::to_string(tris[t][(k + 1) % 3]) + " has one triangle",
                           "repair it first (ultramesh-cli repair)");
      out[t][k] = it->second;
    }
  return out;
}

/// Faces with a non-manifold edge (not exactly two faces, or two that run it the same way) or
/// a non-manifold vertex (its faces are not one fan through the edges around it, or it has a
/// single face): Table 3.1's errors. Works on any triangle list over `vertices` vertices.
struct ManifoldErrors {
  std::vector<char> bad_face;   ///< per face
  std::size_t faces = 0, edges = 0, vertices = 0;
};

inline ManifoldErrors manifold_errors(const std::vector<std::array<std::uint32_t, 3>>& tris, std::size_t vertices) {
  ManifoldErrors out;
  out.bad_face.assign(tris.size(), 0);
  // (smaller, larger, face, +1 when the face runs smaller -> larger), sorted by edge.
  std::vector<std::tuple<std::uint32_t, std::uint32_t, std::uint32_t, int>> half;
  half.reserve(3 * tris.size());
  for (std::uint32_t f = 0; f < tris.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = tris[f][k], b = tris[f][(k + 1) % 3];
      half.emplace_back(std::min(a, b), std::max(a, b), f, a < b ? 1 : -1);
    }
  std::sort(half.begin(), half.end());
  for (std::size_t i = 0; i < half.size();) {
    std::size_t j = i;
    while (j < half.size() && std::get<0>(half[j]) == std::get<0>(half[i]) && std::get<1>(half[j]) == std::get<1>(half[i])) ++j;
    const bool ok = j - i == 2 && std::get<3>(half[i]) != std::get<3>(half[i + 1]);
    if (!ok) {
      ++out.edges;
      for (std::size_t k = i; k < j; ++k) out.bad_face[std::get<2>(half[k])] = 1;
    }
    i = j;
  }
  std::vector<std::vector<std::uint32_t>> faces_of(vertices);
  for (std::uint32_t f = 0; f < tris.size(); ++f)
    for (std::uint32_t v : tris[f]) faces_of[v].push_back(f);
  for (std::uint32_t v = 0; v < faces_of.size(); ++v) {
    const auto& fs = faces_of[v];
    if (fs.empty()) continue;
    bool one = fs.size() >= 2;
    if (one) {
      UnionFind uf(fs.size());
      for (std::size_t a = 0; a < fs.size(); ++a)
        for (std::size_t b = a + 1; b < fs.size(); ++b) {
          bool shared = false;
          for (std::uint32_t x : tris[fs[a]])
            for (std::uint32_t y : tris[fs[b]]) shared = shared || (x == y && x != v);
          if (shared) uf.unite(a, b);
        }
      for (std::size_t a = 1; a < fs.size(); ++a) one = one && uf.find(a) == uf.find(0);
    }
    if (one) continue;
    ++out.vertices;
    for (std::uint32_t f : fs) out.bad_face[f] = 1;
  }
  out.faces = static_cast<std::size_t>(std::count(out.bad_face.begin(), out.bad_face.end(), 1));
  return out;
}

}  // namespace um::detail
