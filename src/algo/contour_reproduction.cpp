// Slicing a mesh at the section planes and comparing with the outlines: see
// contour_reproduction.h.
#include "algo/contour_reproduction.h"

#include <CGAL/AABB_segment_primitive.h>
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <tuple>

#include "algo/tiler.h"

namespace um {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Segment = K::Segment_3;
using Primitive = CGAL::AABB_segment_primitive<K, std::vector<Segment>::const_iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

struct Seg2 {
  Vec2 a, b;
};

// The largest distance from the vertices and midpoints of `from` to the segments of `to`
// (infinity when `to` is empty and `from` is not).
double one_sided(const std::vector<Seg2>& from, const std::vector<Seg2>& to) {
  if (from.empty()) return 0;
  if (to.empty()) return std::numeric_limits<double>::infinity();
  std::vector<Segment> segs;
  segs.reserve(to.size());
  for (const Seg2& s : to) segs.emplace_back(K::Point_3(s.a.x, s.a.y, 0), K::Point_3(s.b.x, s.b.y, 0));
  Tree tree(segs.begin(), segs.end());
  tree.accelerate_distance_queries();
  double worst = 0;
  for (const Seg2& s : from)
    for (const Vec2 p : {s.a, Vec2{(s.a.x + s.b.x) / 2, (s.a.y + s.b.y) / 2}})
      worst = std::max(worst, tree.squared_distance(K::Point_3(p.x, p.y, 0)));
  return std::sqrt(worst);
}

}  // namespace

ContourReproduction check_contour_reproduction(const SurfaceMesh& mesh, const Series& series,
                                               const std::string& object,
                                               const ReproductionOptions& options, Progress& progress) {
  return check_contour_reproduction(mesh, series, clean_outlines(series, object), options, progress);
}

ContourReproduction check_contour_reproduction(const SurfaceMesh& mesh, const Series& series,
                                               const SectionOutlines& outlines,
                                               const ReproductionOptions& options, Progress& progress) {
  return check_contour_reproduction(WeldedPieces(MeshPieces::of(mesh)), series, outlines, options, progress);
}

ContourReproduction check_contour_reproduction(const WeldedPieces& pieces, const Series& series,
                                               const SectionOutlines& outlines,
                                               const ReproductionOptions& options, Progress& progress) {
  ContourReproduction out;
  const std::size_t n = series.sections.size();
  std::vector<std::vector<Seg2>> expected(n);
  double scale = 0;
  for (std::size_t s = 0; s < n && s < outlines.rings.size(); ++s)
    for (const auto& ring : outlines.rings[s])
      for (std::size_t i = 0; i < ring.size(); ++i) {
        expected[s].push_back({ring[i], ring[(i + 1) % ring.size()]});
        scale = std::max({scale, std::abs(ring[i].x), std::abs(ring[i].y)});
      }
  out.tolerance = options.relative_tolerance * (1 + scale);

  // Each section is sliced from the pieces whose z range (their boxes, from the numbering)
  // holds its plane, and the sections with the same pieces are sliced together (one pass over
  // those pieces).
  std::map<std::vector<std::size_t>, std::vector<std::size_t>> sections_of_pieces;
  for (std::size_t s = 0; s < n; ++s) {
    std::vector<std::size_t> covering;
    const double z = series.sections[s].z;
    for (std::size_t k = 0; k < pieces.count(); ++k)
      if (pieces.count() == 1 || (pieces.box(k).lo.z <= z && z <= pieces.box(k).hi.z)) covering.push_back(k);
    sections_of_pieces[covering].push_back(s);
  }

  std::vector<std::vector<Seg2>> slice(n);
  std::vector<double> deviation(n, -1);  // -1: nothing to compare
  for (const auto& [covering, sections] : sections_of_pieces) {
    // Section planes, sorted, with their section positions (several sections may share a z).
    std::vector<std::pair<double, std::size_t>> planes;
    for (std::size_t s : sections) planes.push_back({series.sections[s].z, s});
    std::sort(planes.begin(), planes.end());
    // Edges lying in a plane wait for the sides of their triangles: bit 1 above, 2 below.
    struct InPlaneEdge {
      unsigned sides = 0;
      Vec2 a, b;
    };
    std::map<std::tuple<std::size_t, std::uint32_t, std::uint32_t>, InPlaneEdge> in_plane_edges;
    for (std::size_t k : covering) {
      const WeldedPiece piece = pieces.piece(k);
      const auto& P = piece.positions();
      auto crossing = [&](std::uint32_t a, std::uint32_t b, double z) {
        if (piece.global(a) > piece.global(b)) std::swap(a, b);  // the same point whichever triangle asks
        const Vec3 &pa = P[a], &pb = P[b];
        const double t = (z - pa.z) / (pb.z - pa.z);
        return Vec2{pa.x + t * (pb.x - pa.x), pa.y + t * (pb.y - pa.y)};
      };
      const auto& tris = piece.triangles();
      for (std::size_t ti = 0; ti < tris.size(); ++ti) {
        if (ti % 65536 == 0) progress.throw_if_cancelled();
        const auto& t = tris[ti];
        const double zlo = std::min({P[t[0]].z, P[t[1]].z, P[t[2]].z});
        const double zhi = std::max({P[t[0]].z, P[t[1]].z, P[t[2]].z});
        auto it = std::lower_bound(planes.begin(), planes.end(), std::make_pair(zlo, std::size_t{0}));
        for (; it != planes.end() && it->first <= zhi; ++it) {
          const double z = it->first;
          const std::size_t s = it->second;
          int sign[3], zero = 0;
          for (int q = 0; q < 3; ++q) {
            const double d = P[t[q]].z;
            sign[q] = d > z ? 1 : d < z ? -1 : 0;
            zero += sign[q] == 0;
          }
          if (zero == 3) {
            ++out.in_plane_triangles;
            continue;
          }
          if (zero == 2) {
            for (int q = 0; q < 3; ++q)
              if (sign[q] != 0) {
                std::uint32_t a = t[(q + 1) % 3], b = t[(q + 2) % 3];
                if (piece.global(a) > piece.global(b)) std::swap(a, b);
                InPlaneEdge& e = in_plane_edges[{s, piece.global(a), piece.global(b)}];
                e.sides |= sign[q] > 0 ? 1u : 2u;
                e.a = Vec2{P[a].x, P[a].y};
                e.b = Vec2{P[b].x, P[b].y};
              }
            continue;
          }
          if (zero == 1) {
            int k0 = 0;
            while (sign[k0] != 0) ++k0;
            const int k1 = (k0 + 1) % 3, k2 = (k0 + 2) % 3;
            if (sign[k1] != sign[k2]) slice[s].push_back({Vec2{P[t[k0]].x, P[t[k0]].y}, crossing(t[k1], t[k2], z)});
            continue;
          }
          std::vector<Vec2> pts;
          for (int q = 0; q < 3; ++q) {
            const int q1 = (q + 1) % 3;
            if (sign[q] != sign[q1]) pts.push_back(crossing(t[q], t[q1], z));
          }
          if (pts.size() == 2) slice[s].push_back({pts[0], pts[1]});
        }
      }
    }
    for (const auto& [key, e] : in_plane_edges)
      if (e.sides == 3u) slice[std::get<0>(key)].push_back({e.a, e.b});
    for (std::size_t s : sections) {
      if (slice[s].empty() && expected[s].empty()) continue;
      deviation[s] = std::max(one_sided(slice[s], expected[s]), one_sided(expected[s], slice[s]));
    }
    // Only the figures stay; a section's slice is not needed again.
    for (std::size_t s : sections)
      if (deviation[s] <= out.tolerance) std::vector<Seg2>().swap(slice[s]);
  }

  for (std::size_t s = 0; s < n; ++s) {
    if (deviation[s] < 0) continue;
    ++out.sections_checked;
    const double dev = deviation[s];
    const int index = series.sections[s].index;
    if (out.worst_section < 0 || dev > out.max_deviation) {
      out.max_deviation = dev;
      out.worst_section = index;
    }
    if (dev > out.tolerance) {
      const double to_outline = one_sided(slice[s], expected[s]), to_slice = one_sided(expected[s], slice[s]);
      char buf[256];
      if (expected[s].empty())
        std::snprintf(buf, sizeof buf, "section %d: the mesh crosses the section plane (%zu slice segments) where the object has no contour", index, slice[s].size());
      else if (slice[s].empty())
        std::snprintf(buf, sizeof buf, "section %d: the object's contours (%zu edges) are not on the mesh: it does not cross this section's plane", index, expected[s].size());
      else
        std::snprintf(buf, sizeof buf, "section %d: the slice deviates from the contours by %.3g (slice to contours %.3g, contours to slice %.3g; tolerance %.3g)",
                      index, dev, to_outline, to_slice, out.tolerance);
      out.problems.push_back(buf);
    }
  }
  if (out.in_plane_triangles)
    out.problems.push_back(std::to_string(out.in_plane_triangles) +
                           " triangle(s) lie in a section plane: the slice there is not a curve");
  return out;
}

}  // namespace um
