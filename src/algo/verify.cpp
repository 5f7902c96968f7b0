#include "algo/verify.h"

#include "algo/detail/triangle_pairs.h"
#include "algo/detail/union_find.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/intersections.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <sstream>

#include "core/errors.h"

// Why not Polygon_mesh_processing::self_intersections: in CGAL 5.5 it needs a valid halfedge
// mesh (CGAL::Surface_mesh), which cannot hold the non-manifold edges and vertices a verifier
// must still judge, and there is no triangle-soup variant yet. So the same scheme is done here
// on the soup: CGAL's box_intersection_d finds the candidate pairs, and the exact Epick
// predicates decide each pair, with shared vertices/edges taken from our own indices.

namespace um {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P3 = K::Point_3;
using T3 = K::Triangle_3;
using S3 = K::Segment_3;
using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, std::uint32_t>;

constexpr double kPi = 3.14159265358979323846;

using detail::UnionFind;

struct HalfEdge {
  std::uint64_t key;  // (min << 32) | max
  std::uint32_t face;
  std::uint8_t slot;     // the edge runs from corner slot to corner slot+1
  bool forward;          // runs min -> max
  bool operator<(const HalfEdge& o) const { return key < o.key || (key == o.key && face < o.face); }
};

std::string edge_str(std::uint64_t key) {
  return std::to_string(key >> 32) + "-" + std::to_string(key & 0xffffffffu);
}

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

P3 pt(const Vec3& v) { return P3(v.x, v.y, v.z); }

/// Solid angle of triangle abc seen from p (van Oosterom & Strackee), signed.
double solid_angle(Vec3 p, Vec3 a, Vec3 b, Vec3 c) {
  a = a - p;
  b = b - p;
  c = c - p;
  const double la = norm(a), lb = norm(b), lc = norm(c);
  const double numer = dot(a, cross(b, c));
  const double den = la * lb * lc + dot(a, b) * lc + dot(a, c) * lb + dot(b, c) * la;
  return 2.0 * std::atan2(numer, den);
}

/// Whether two non-degenerate triangles meet other than in what they share by index.
bool triangles_intersect(const SurfaceMesh::Triangle& s, const SurfaceMesh::Triangle& t,
                         const std::vector<Vec3>& P) {
  return detail::triangles_meet({s, {P[s[0]], P[s[1]], P[s[2]]}}, {t, {P[t[0]], P[t[1]], P[t[2]]}});
}

}  // namespace

namespace {

/// A piece's half-edges keyed by global vertex numbers, sorted.
std::vector<HalfEdge> sorted_half_edges(const WeldedPiece& p) {
  const auto& T = p.triangles();
  std::vector<HalfEdge> he;
  he.reserve(3 * T.size());
  for (std::uint32_t f = 0; f < T.size(); ++f)
    for (std::uint8_t k = 0; k < 3; ++k) {
      const std::uint32_t a = p.global(T[f][k]), b = p.global(T[f][(k + 1) % 3]);
      const std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
      he.push_back({(lo << 32) | hi, f, k, a < b});
    }
  std::sort(he.begin(), he.end());
  return he;
}

/// Triangles 0..n-1 by component (faces united through their shared edges), the components
/// numbered in the order of their first triangle; `count` gets their number.
std::vector<std::uint32_t> number_components(UnionFind& faces, std::size_t n, std::size_t& count) {
  std::vector<std::uint32_t> comp(n), id(n, UINT32_MAX);
  count = 0;
  for (std::size_t f = 0; f < n; ++f) {
    const std::size_t r = faces.find(f);
    if (id[r] == UINT32_MAX) id[r] = static_cast<std::uint32_t>(count++);
    comp[f] = id[r];
  }
  return comp;
}

/// The piece's components within the piece (edges within it), as number_components numbers them.
std::vector<std::uint32_t> piece_components(const WeldedPiece& p) {
  const std::vector<HalfEdge> he = sorted_half_edges(p);
  UnionFind faces(p.triangles().size());
  for (std::size_t i = 0; i < he.size();) {
    std::size_t j = i;
    while (j < he.size() && he[j].key == he[i].key) ++j;
    for (std::size_t k = i + 1; k < j; ++k) faces.unite(he[i].face, he[k].face);
    i = j;
  }
  std::size_t count = 0;
  return number_components(faces, p.triangles().size(), count);
}

/// The smallest listed intersecting pairs, whatever order they are found in (so the list does
/// not depend on how the mesh is cut into pieces).
void list_pair(MeshCertificate& c, std::uint32_t f, std::uint32_t g) {
  if (f > g) std::swap(f, g);
  ++c.self_intersecting_pairs;
  auto& l = c.intersecting_pairs;
  const std::pair<std::uint32_t, std::uint32_t> p{f, g};
  if (l.size() == MeshCertificate::kMaxListedPairs && !(p < l.back())) return;
  l.insert(std::upper_bound(l.begin(), l.end(), p), p);
  if (l.size() > MeshCertificate::kMaxListedPairs) l.pop_back();
}

bool boxes_meet(const Box3& a, const Box3& b) {
  return !(a.hi.x < b.lo.x || b.hi.x < a.lo.x || a.hi.y < b.lo.y || b.hi.y < a.lo.y || a.hi.z < b.lo.z ||
           b.hi.z < a.lo.z);
}

bool degenerate_triangle(const std::vector<Vec3>& P, const SurfaceMesh::Triangle& t) {
  return CGAL::collinear(pt(P[t[0]]), pt(P[t[1]]), pt(P[t[2]]));
}

}  // namespace

MeshCertificate certify_mesh(const SurfaceMesh& mesh, Progress& progress) {
  return certify_mesh(WeldedPieces(MeshPieces::of(mesh)), progress);
}

MeshCertificate certify_mesh(const WeldedPieces& pieces, Progress& progress) {
  MeshCertificate c;
  const std::size_t nf = pieces.triangles();
  const std::size_t np = pieces.count();
  c.triangles = nf;
  c.vertices = pieces.vertices();
  progress.set_total_weight(4.0);
  progress.begin_stage("verify: edges, vertices, triangles", 2.0);

  // What crosses from piece to piece: edges whose two ends are on a shared plane (their
  // half-edges so far) and the vertices there (the fans around them so far, as labels).
  struct SharedEdge {
    std::size_t count = 0;
    bool forward[2] = {false, false};
    std::size_t comp = 0, lo_fan = 0, hi_fan = 0;
  };
  struct SharedVertex {
    std::vector<std::size_t> fans;
    bool used = false;
  };
  std::map<std::uint64_t, SharedEdge> shared_edges, next_shared_edges;
  std::map<std::uint32_t, SharedVertex> shared_vertices;
  UnionFind comps, fans;  // grow as pieces bring components and fans
  // Per piece component (label): its first triangle, box, signed volume and triangles.
  std::vector<std::uint32_t> comp_first_face;
  std::vector<Box3> comp_box;
  std::vector<double> comp_volume;
  std::vector<std::size_t> comp_size;
  std::vector<std::uint32_t> only_piece_comp;  // one piece: its triangles' components, kept for the passes below
  std::vector<std::size_t> comp_label_base(np, 0);

  std::size_t edges = 0, used_vertices = 0;
  std::uint64_t first_boundary = UINT64_MAX, first_nm = UINT64_MAX, first_incons = UINT64_MAX;
  std::size_t first_nm_count = 0;
  std::uint32_t first_nm_vertex = UINT32_MAX;
  std::uint32_t first_degenerate = UINT32_MAX;
  SurfaceMesh::Triangle first_degenerate_vertices{};
  double min_a = 180, max_a = 0, area = 0, volume6 = 0;
  bool have_origin = false;
  Vec3 o{};

  auto classify_edge = [&](std::uint64_t key, std::size_t n, bool f0, bool f1) {
    ++edges;
    if (n == 1) {
      ++c.boundary_edges;
      first_boundary = std::min(first_boundary, key);
    } else if (n > 2) {
      ++c.non_manifold_edges;
      if (key < first_nm) {
        first_nm = key;
        first_nm_count = n;
      }
    } else if (f0 == f1) {
      ++c.inconsistent_edges;
      first_incons = std::min(first_incons, key);
    }
  };
  auto finish_vertex = [&](std::uint32_t g, const SharedVertex& sv) {
    if (!sv.used) {
      ++c.isolated_vertices;
      return;
    }
    ++used_vertices;
    std::set<std::size_t> roots;
    for (std::size_t l : sv.fans) roots.insert(fans.find(l));
    if (roots.size() > 1) {
      ++c.non_manifold_vertices;
      first_nm_vertex = std::min(first_nm_vertex, g);
    }
  };

  for (std::size_t k = 0; k < np; ++k) {
    progress.throw_if_cancelled();
    const WeldedPiece p = pieces.piece(k);
    const auto& P = p.positions();
    const auto& T = p.triangles();
    const std::size_t pf = T.size(), pv = p.num_vertices();
    if (!have_origin && pv > 0) {
      o = P[0];  // global vertex 0: no earlier piece has vertices
      have_origin = true;
    }

    // ---- edges within the piece; those on a shared plane wait for the other piece
    std::vector<HalfEdge> he = sorted_half_edges(p);
    progress.throw_if_cancelled();
    UnionFind faces(pf), corners(3 * pf);
    struct Group {
      HalfEdge first;       // the edge's first half-edge in the piece
      bool second_forward;  // its second's direction, if any
      std::size_t n;
      bool both_imported, both_exported;
    };
    std::vector<Group> groups_on_planes;
    auto local_end = [&](const HalfEdge& h, std::uint32_t g) {
      const std::uint32_t a = T[h.face][h.slot];
      return p.global(a) == g ? a : T[h.face][(h.slot + 1) % 3];
    };
    auto corner_of = [&](const HalfEdge& h, bool want_lo) {
      const std::uint32_t lo = static_cast<std::uint32_t>(h.key >> 32);
      const bool a_is_lo = p.global(T[h.face][h.slot]) == lo;
      const std::uint8_t slot = (a_is_lo == want_lo) ? h.slot : static_cast<std::uint8_t>((h.slot + 1) % 3);
      return 3 * static_cast<std::size_t>(h.face) + slot;
    };
    for (std::size_t i = 0; i < he.size();) {
      std::size_t j = i;
      while (j < he.size() && he[j].key == he[i].key) ++j;
      const std::size_t n = j - i;
      for (std::size_t m = i + 1; m < j; ++m) {
        faces.unite(he[i].face, he[m].face);
        // The umbrella of a vertex is connected through the edges around it.
        corners.unite(corner_of(he[i], true), corner_of(he[m], true));
        corners.unite(corner_of(he[i], false), corner_of(he[m], false));
      }
      const std::uint32_t lo = local_end(he[i], static_cast<std::uint32_t>(he[i].key >> 32));
      const std::uint32_t hi = local_end(he[i], static_cast<std::uint32_t>(he[i].key & 0xffffffffu));
      const bool bi = p.imported(lo) && p.imported(hi), be = p.exported(lo) && p.exported(hi);
      if (bi || be) groups_on_planes.push_back({he[i], n > 1 && he[i + 1].forward, n, bi, be});
      else classify_edge(he[i].key, n, he[i].forward, n > 1 && he[i + 1].forward);
      i = j;
    }
    he.clear();
    he.shrink_to_fit();  // before the self-intersection test, the peak

    // ---- components within the piece, labelled for the whole surface
    std::size_t piece_comps = 0;
    std::vector<std::uint32_t> comp = number_components(faces, pf, piece_comps);
    comp_label_base[k] = comp_first_face.size();
    for (std::size_t q = 0; q < piece_comps; ++q) {
      comps.add();
      comp_first_face.push_back(UINT32_MAX);
      comp_box.emplace_back();
      comp_volume.push_back(0.0);
      comp_size.push_back(0);
    }

    // ---- vertices: fans within the piece; a shared vertex's fans are labelled
    std::vector<std::size_t> fan_root(pv, SIZE_MAX);
    std::vector<char> vertex_nm(pv, 0);
    std::map<std::size_t, std::size_t> fan_label;  // corner root -> label, at shared vertices
    auto shared_vertex = [&](std::uint32_t v) { return p.imported(v) || p.exported(v); };
    for (std::size_t f = 0; f < pf; ++f)
      for (int q = 0; q < 3; ++q) {
        const std::uint32_t v = T[f][q];
        const std::size_t r = corners.find(3 * f + q);
        if (shared_vertex(v)) {
          SharedVertex& sv = shared_vertices[p.global(v)];
          sv.used = true;
          const auto [it, fresh] = fan_label.emplace(r, 0);
          if (fresh) {
            it->second = fans.add();
            sv.fans.push_back(it->second);
          }
          continue;
        }
        if (fan_root[v] == SIZE_MAX) fan_root[v] = r;
        else if (fan_root[v] != r && !vertex_nm[v]) {
          vertex_nm[v] = 1;
          ++c.non_manifold_vertices;
          first_nm_vertex = std::min(first_nm_vertex, p.global(v));
        }
      }
    for (std::uint32_t v = 0; v < pv; ++v) {
      if (shared_vertex(v)) {
        shared_vertices[p.global(v)];  // known, even if no triangle of this piece uses it
        continue;
      }
      (fan_root[v] == SIZE_MAX ? c.isolated_vertices : used_vertices)++;
    }

    // ---- edges on the shared planes: joined with the previous piece's, or handed to the next
    for (const Group& g : groups_on_planes) {
      const HalfEdge& h = g.first;
      SharedEdge e;
      e.count = g.n;
      e.forward[0] = h.forward;
      e.forward[1] = g.second_forward;
      e.comp = comp_label_base[k] + comp[h.face];
      e.lo_fan = fan_label.at(corners.find(corner_of(h, true)));
      e.hi_fan = fan_label.at(corners.find(corner_of(h, false)));
      if (g.both_imported) {
        const auto it = shared_edges.find(h.key);
        if (it != shared_edges.end()) {
          const SharedEdge& before = it->second;
          comps.unite(before.comp, e.comp);
          fans.unite(before.lo_fan, e.lo_fan);
          fans.unite(before.hi_fan, e.hi_fan);
          const bool f[2] = {e.forward[0], e.forward[1]};
          e.forward[0] = before.forward[0];
          e.forward[1] = before.count > 1 ? before.forward[1] : f[0];
          e.count += before.count;
          e.comp = before.comp;
          e.lo_fan = before.lo_fan;
          e.hi_fan = before.hi_fan;
          shared_edges.erase(it);
        }
      }
      if (g.both_exported) next_shared_edges[h.key] = e;
      else classify_edge(h.key, e.count, e.forward[0], e.forward[1]);
    }
    // The previous piece's edges this piece does not have are complete, unless both their ends
    // go on to the next piece too (a piece flat in the shared plane: the edge may come back).
    std::map<std::uint32_t, std::uint32_t> passed_on;  // global -> local, imported and exported
    for (std::uint32_t v = 0; v < pv; ++v)
      if (p.imported(v) && p.exported(v)) passed_on.emplace(p.global(v), v);
    for (auto& [key, e] : shared_edges) {
      if (passed_on.count(static_cast<std::uint32_t>(key >> 32)) &&
          passed_on.count(static_cast<std::uint32_t>(key & 0xffffffffu)))
        next_shared_edges.emplace(key, e);
      else
        classify_edge(key, e.count, e.forward[0], e.forward[1]);
    }
    shared_edges = std::move(next_shared_edges);
    next_shared_edges.clear();
    for (std::uint32_t v = 0; v < pv; ++v)
      if (p.imported(v) && !p.exported(v)) {
        const auto it = shared_vertices.find(p.global(v));
        if (it == shared_vertices.end()) continue;
        finish_vertex(it->first, it->second);
        shared_vertices.erase(it);
      }
    progress.throw_if_cancelled();

    // ---- geometry per triangle
    std::vector<char> degenerate(pf, 0);
    for (std::size_t f = 0; f < pf; ++f) {
      const Vec3 a = P[T[f][0]], b = P[T[f][1]], d = P[T[f][2]];
      const std::size_t label = comp_label_base[k] + comp[f];
      const std::uint32_t gf = p.first_triangle + static_cast<std::uint32_t>(f);
      comp_first_face[label] = std::min(comp_first_face[label], gf);
      ++comp_size[label];
      const double v6 = dot(a - o, cross(b - o, d - o));
      comp_volume[label] += v6 / 6.0;
      volume6 += v6;
      area += 0.5 * norm(cross(b - a, d - a));
      comp_box[label].extend(a);
      comp_box[label].extend(b);
      comp_box[label].extend(d);
      if (degenerate_triangle(P, T[f])) {
        degenerate[f] = 1;
        if (c.degenerate_triangles++ == 0 || gf < first_degenerate) {
          first_degenerate = gf;
          first_degenerate_vertices = {p.global(T[f][0]), p.global(T[f][1]), p.global(T[f][2])};
        }
        continue;
      }
      const Vec3 q[3] = {a, b, d};
      for (int m = 0; m < 3; ++m) {
        const Vec3 u = q[(m + 1) % 3] - q[m], w = q[(m + 2) % 3] - q[m];
        const double ang = std::atan2(norm(cross(u, w)), dot(u, w)) * 180.0 / kPi;
        min_a = std::min(min_a, ang);
        max_a = std::max(max_a, ang);
      }
    }

    // ---- self-intersections within the piece
    {
      std::vector<Box> boxes;
      boxes.reserve(pf);
      for (std::uint32_t f = 0; f < pf; ++f) {
        if (degenerate[f]) continue;
        const P3 a = pt(P[T[f][0]]), b = pt(P[T[f][1]]), d = pt(P[T[f][2]]);
        boxes.emplace_back(a.bbox() + b.bbox() + d.bbox(), f);
      }
      std::size_t calls = 0;
      auto callback = [&](const Box& x, const Box& y) {
        if ((++calls & 0xfff) == 0) progress.throw_if_cancelled();
        if (triangles_intersect(T[x.info()], T[y.info()], P))
          list_pair(c, p.first_triangle + x.info(), p.first_triangle + y.info());
      };
      CGAL::box_self_intersection_d(boxes.begin(), boxes.end(), callback);
    }
    if (np == 1) only_piece_comp = std::move(comp);
    progress.advance(double(k + 1) / double(np));
  }
  for (const auto& [key, e] : shared_edges) classify_edge(key, e.count, e.forward[0], e.forward[1]);
  for (const auto& [g, sv] : shared_vertices) finish_vertex(g, sv);
  shared_edges.clear();
  shared_vertices.clear();

  // ---- components of the whole surface, numbered by their first triangle
  std::vector<std::size_t> comp_of_label(comp_first_face.size());
  std::vector<double> volume_of;
  std::vector<Box3> box_of_comp;
  std::vector<std::uint32_t> comp_first;
  {
    std::map<std::size_t, std::uint32_t> first_of_root;
    for (std::size_t l = 0; l < comp_first_face.size(); ++l) {
      auto [it, fresh] = first_of_root.emplace(comps.find(l), comp_first_face[l]);
      if (!fresh) it->second = std::min(it->second, comp_first_face[l]);
    }
    std::vector<std::pair<std::uint32_t, std::size_t>> order;  // (first triangle, root)
    for (const auto& [root, first] : first_of_root) order.push_back({first, root});
    std::sort(order.begin(), order.end());
    std::map<std::size_t, std::size_t> index_of_root;
    for (const auto& [first, root] : order) {
      index_of_root[root] = comp_first.size();
      comp_first.push_back(first);
    }
    volume_of.assign(comp_first.size(), 0.0);
    box_of_comp.assign(comp_first.size(), Box3{});
    for (std::size_t l = 0; l < comp_first_face.size(); ++l) {
      const std::size_t i = index_of_root.at(comps.find(l));
      comp_of_label[l] = i;
      volume_of[i] += comp_volume[l];
      box_of_comp[i].extend(comp_box[l].lo);
      box_of_comp[i].extend(comp_box[l].hi);
    }
  }
  c.components = comp_first.size();
  if (nf > c.degenerate_triangles) {
    c.min_angle_deg = min_a;
    c.max_angle_deg = max_a;
  }
  c.area = area;
  c.volume = have_origin ? volume6 / 6.0 : 0.0;
  progress.advance(1.0);

  // ---- verdicts on topology
  c.closed = nf > 0 && c.boundary_edges == 0;
  c.manifold = c.non_manifold_edges == 0 && c.non_manifold_vertices == 0;
  const long long chi = static_cast<long long>(used_vertices) - static_cast<long long>(edges) +
                        static_cast<long long>(nf);
  c.genus = static_cast<int>((2 * static_cast<long long>(c.components) - chi) / 2);

  // The pieces again, with each triangle's component of the whole surface.
  auto for_each_triangle = [&](auto&& visit) {
    for (std::size_t k = 0; k < np; ++k) {
      progress.throw_if_cancelled();
      const WeldedPiece p = pieces.piece(k);
      const std::vector<std::uint32_t> recomputed = np == 1 ? std::vector<std::uint32_t>() : piece_components(p);
      const std::vector<std::uint32_t>& comp = np == 1 ? only_piece_comp : recomputed;
      for (std::size_t f = 0; f < p.triangles().size(); ++f)
        visit(p, f, comp_of_label[comp_label_base[k] + comp[f]]);
    }
  };

  std::vector<std::string> orientation_problems;
  if (c.closed && c.manifold && c.inconsistent_edges == 0) {
    // Nesting depth of each component among the others (see verify.h).
    c.oriented_outward = true;
    std::vector<int> depth(c.components, 0);
    if (c.components > 1) {
      // Component i is inside j when its box is inside j's box and every sampled vertex of
      // it (up to 8, spread over its triangles) has |winding number| > 1/2 with respect to j.
      // Components that cross each other (some samples in, some out) are not nested; their
      // crossing is reported as self-intersections.
      std::vector<std::size_t> size(c.components, 0);
      for (std::size_t l = 0; l < comp_first_face.size(); ++l) size[comp_of_label[l]] += comp_size[l];
      struct Candidate {
        std::size_t i, j;
        bool inside = true;
      };
      std::vector<Candidate> list;
      for (std::size_t i = 0; i < c.components; ++i) {
        const Box3& bi = box_of_comp[i];
        for (std::size_t j = 0; j < c.components; ++j) {
          const Box3& b = box_of_comp[j];
          if (j == i || bi.lo.x < b.lo.x || bi.hi.x > b.hi.x || bi.lo.y < b.lo.y || bi.hi.y > b.hi.y ||
              bi.lo.z < b.lo.z || bi.hi.z > b.hi.z)
            continue;
          list.push_back({i, j});
        }
      }
      if (!list.empty()) {
        // The samples: triangle k * size / min(8, size) of the component, corner k % 3.
        std::vector<std::vector<Vec3>> samples(c.components);
        std::vector<std::size_t> seen(c.components, 0);
        std::vector<char> wanted(c.components, 0);
        for (const Candidate& cd : list) wanted[cd.i] = 1;
        for_each_triangle([&](const WeldedPiece& p, std::size_t f, std::size_t i) {
          const std::size_t rank = seen[i]++;
          if (!wanted[i]) return;
          const std::size_t m = std::min<std::size_t>(8, size[i]);
          const std::size_t s = samples[i].size();
          if (s < m && rank == s * size[i] / m) samples[i].push_back(p.positions()[p.triangles()[f][s % 3]]);
        });
        // One sample at a time for every candidate still inside, as the winding numbers are
        // sums over j's triangles in order.
        for (std::size_t s = 0; s < 8; ++s) {
          std::vector<std::vector<std::size_t>> by_j(c.components);
          bool any = false;
          for (std::size_t q = 0; q < list.size(); ++q)
            if (list[q].inside && s < samples[list[q].i].size()) {
              by_j[list[q].j].push_back(q);
              any = true;
            }
          if (!any) break;
          std::vector<double> w(list.size(), 0.0);
          for_each_triangle([&](const WeldedPiece& p, std::size_t f, std::size_t j) {
            if (by_j[j].empty()) return;
            const auto& P = p.positions();
            const auto& t = p.triangles()[f];
            for (std::size_t q : by_j[j]) w[q] += solid_angle(samples[list[q].i][s], P[t[0]], P[t[1]], P[t[2]]);
          });
          for (std::size_t q = 0; q < list.size(); ++q)
            if (list[q].inside && s < samples[list[q].i].size() && !(std::abs(w[q]) > 2 * kPi))
              list[q].inside = false;  // |winding number| <= 1/2: outside
        }
        for (const Candidate& cd : list)
          if (cd.inside) ++depth[cd.i];
      }
    }
    for (std::size_t i = 0; i < c.components; ++i) {
      const bool want_positive = depth[i] % 2 == 0;
      const double v = volume_of[i];
      if (want_positive ? !(v > 0) : !(v < 0)) {
        c.oriented_outward = false;
        if (orientation_problems.size() < 5)
          orientation_problems.push_back(
              "component " + std::to_string(i) + " (first triangle " + std::to_string(comp_first[i]) +
              ") has signed volume " + num(v) +
              (depth[i] == 0 ? ": it faces inward (triangles should be counter-clockwise seen from outside)"
                             : " but lies inside " + std::to_string(depth[i]) +
                                   " other component(s), so it should be " +
                                   (want_positive ? "positive" : "negative (a cavity facing inward)")));
      }
    }
  }
  progress.throw_if_cancelled();

  // ---- self-intersections between pieces whose boxes meet (within each piece: above)
  progress.begin_stage("verify: self-intersections", 2.0);
  for (std::size_t a = 0; a < np; ++a)
    for (std::size_t b = a + 1; b < np; ++b) {
      if (!boxes_meet(pieces.box(a), pieces.box(b))) continue;
      progress.throw_if_cancelled();
      const WeldedPiece pa = pieces.piece(a), pb = pieces.piece(b);
      // Both pieces in one numbering: a's vertices, then b's that are not a's.
      std::vector<Vec3> P(pa.positions());
      std::map<std::uint32_t, std::uint32_t> local_in_a;
      for (std::uint32_t v = 0; v < pa.num_vertices(); ++v)
        if (pa.exported(v) || pa.imported(v)) local_in_a.emplace(pa.global(v), v);
      std::vector<std::uint32_t> map_b(pb.num_vertices());
      for (std::uint32_t v = 0; v < pb.num_vertices(); ++v) {
        const auto it = pb.imported(v) ? local_in_a.find(pb.global(v)) : local_in_a.end();
        if (it != local_in_a.end()) map_b[v] = it->second;
        else {
          map_b[v] = static_cast<std::uint32_t>(P.size());
          P.push_back(pb.positions()[v]);
        }
      }
      std::vector<SurfaceMesh::Triangle> T(pa.triangles());
      const std::size_t a_triangles = T.size();
      for (const auto& t : pb.triangles()) T.push_back({map_b[t[0]], map_b[t[1]], map_b[t[2]]});
      std::vector<Box> boxes_a, boxes_b;
      for (std::uint32_t f = 0; f < T.size(); ++f) {
        const bool in_a = f < a_triangles;
        Box3 tb;
        for (int m = 0; m < 3; ++m) tb.extend(P[T[f][m]]);
        if (!boxes_meet(tb, pieces.box(in_a ? b : a)) || degenerate_triangle(P, T[f])) continue;
        const P3 x = pt(P[T[f][0]]), y = pt(P[T[f][1]]), z = pt(P[T[f][2]]);
        (in_a ? boxes_a : boxes_b).emplace_back(x.bbox() + y.bbox() + z.bbox(), f);
      }
      std::size_t calls = 0;
      auto callback = [&](const Box& x, const Box& y) {
        if ((++calls & 0xfff) == 0) progress.throw_if_cancelled();
        if (!triangles_intersect(T[x.info()], T[y.info()], P)) return;
        auto global = [&](std::uint32_t f) {
          return f < a_triangles ? pa.first_triangle + f : pb.first_triangle + (f - static_cast<std::uint32_t>(a_triangles));
        };
        list_pair(c, global(x.info()), global(y.info()));
      };
      CGAL::box_intersection_d(boxes_a.begin(), boxes_a.end(), boxes_b.begin(), boxes_b.end(), callback);
    }
  c.self_intersection_free = c.self_intersecting_pairs == 0;
  progress.advance(1.0);

  // ---- problems, most basic first
  auto& pr = c.problems;
  if (nf == 0) pr.push_back("empty mesh (no triangles)");
  if (c.boundary_edges)
    pr.push_back(std::to_string(c.boundary_edges) + " boundary edges (holes), first at vertices " +
                 edge_str(first_boundary));
  if (c.non_manifold_edges)
    pr.push_back(std::to_string(c.non_manifold_edges) +
                 " non-manifold edges (more than two triangles), first at vertices " +
                 edge_str(first_nm) + " with " + std::to_string(first_nm_count) + " triangles");
  if (c.non_manifold_vertices)
    pr.push_back(std::to_string(c.non_manifold_vertices) +
                 " non-manifold vertices (triangles around them form separate fans), first vertex " +
                 std::to_string(first_nm_vertex));
  if (c.inconsistent_edges)
    pr.push_back(std::to_string(c.inconsistent_edges) +
                 " edges whose two triangles run the same way (inconsistent orientation), first at "
                 "vertices " + edge_str(first_incons));
  for (auto& s : orientation_problems) pr.push_back(s);
  if (nf > 0 && !c.oriented_outward && orientation_problems.empty())
    pr.push_back("outward orientation not certified: it needs a closed, manifold, consistently "
                 "oriented mesh");
  if (c.degenerate_triangles) {
    const auto& t = first_degenerate_vertices;
    pr.push_back(std::to_string(c.degenerate_triangles) +
                 " degenerate (zero-area) triangles, first triangle " + std::to_string(first_degenerate) +
                 " (vertices " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " +
                 std::to_string(t[2]) + ")");
  }
  if (c.self_intersecting_pairs) {
    std::string s = std::to_string(c.self_intersecting_pairs) +
                    " self-intersecting triangle pairs, first triangles";
    for (std::size_t k = 0; k < std::min<std::size_t>(3, c.intersecting_pairs.size()); ++k)
      s += (k ? ", " : " ") + std::to_string(c.intersecting_pairs[k].first) + "&" +
           std::to_string(c.intersecting_pairs[k].second);
    pr.push_back(s);
  }
  return c;
}

}  // namespace um
