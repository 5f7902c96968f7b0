#pragma once
// Internal to um_algo: triangle adjacency of a closed, manifold, consistently oriented mesh.
#include <array>
#include <cstdint>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/errors.h"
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

}  // namespace um::detail
