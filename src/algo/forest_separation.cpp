// The sandwich separation of a forest: see forest_separation.h.
#include "algo/forest_separation.h"

#include <CGAL/squared_distance_3.h>

#include "algo/detail/triangle_boxes.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <set>
#include <tuple>
#include <unordered_map>

#include "core/errors.h"
#include "core/parallel.h"


namespace um {
namespace {

using Box = detail::IndexBox3;
constexpr double kInf = std::numeric_limits<double>::infinity();
// Held triangles are split until they end this far (in units of δ) from the other object's:
// a little above the certificate's 0.99, for the rounding of the clamps.
constexpr double kSplitUntil = 1.0;

struct Work {
  std::vector<Vec3> pos;
  std::vector<std::array<std::uint32_t, 3>> tri;
  std::vector<bool> on_plane;
  std::vector<double> ceiling, floor;  // clamps, sized once the splits are done
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> edges;  // edge -> triangles
  std::vector<std::uint32_t> root;  // for triangles made this round: the triangle they came from
  std::uint32_t round_start = 0;    // first triangle index made this round

  static std::uint64_t key(std::uint32_t a, std::uint32_t b) {
    return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
  }
  void build_edges() {
    edges.clear();
    for (std::uint32_t t = 0; t < tri.size(); ++t)
      for (int i = 0; i < 3; ++i) edges[key(tri[t][i], tri[t][(i + 1) % 3])].push_back(t);
  }
  void drop(std::uint64_t k, std::uint32_t t) {
    auto& v = edges[k];
    v.erase(std::remove(v.begin(), v.end(), t), v.end());
  }
  // Splits edge ab at its midpoint in every triangle that has it.
  void split(std::uint32_t a, std::uint32_t b, const std::vector<double>& planes) {
    const auto it = edges.find(key(a, b));
    if (it == edges.end() || it->second.empty()) return;
    const std::vector<std::uint32_t> ts = it->second;
    const auto m = static_cast<std::uint32_t>(pos.size());
    pos.push_back(0.5 * (pos[a] + pos[b]));
    on_plane.push_back(std::binary_search(planes.begin(), planes.end(), pos.back().z));
    edges.erase(key(a, b));
    for (std::uint32_t t : ts) {
      auto f = tri[t];
      int i = 0;
      while (!((f[i] == a && f[(i + 1) % 3] == b) || (f[i] == b && f[(i + 1) % 3] == a))) ++i;
      const std::uint32_t x = f[i], y = f[(i + 1) % 3], c = f[(i + 2) % 3];
      const auto t2 = static_cast<std::uint32_t>(tri.size());
      tri[t] = {x, m, c};
      tri.push_back({m, y, c});
      root.push_back(t >= round_start ? root[t - round_start] : t);
      drop(key(y, c), t);
      edges[key(y, c)].push_back(t2);
      edges[key(x, m)].push_back(t);
      edges[key(m, y)].push_back(t2);
      edges[key(m, c)].push_back(t);
      edges[key(m, c)].push_back(t2);
    }
  }
};

double point_segment_2d(Vec2 p, Vec2 a, Vec2 b) { return std::sqrt(distance2_point_segment(p, a, b)); }

// Distance between two triangles in the plane (0 when they overlap or touch), in doubles: the
// zone it decides only needs to be right to a tolerance far below the certificate's 1 % (a pair
// misjudged at about δ is about δ apart anyway), and exact predicates cost half the run.
double cross2(Vec2 a, Vec2 b, Vec2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

bool inside_footprint(Vec2 p, const std::array<Vec2, 3>& T) {
  const double o0 = cross2(T[0], T[1], p), o1 = cross2(T[1], T[2], p), o2 = cross2(T[2], T[0], p);
  return (o0 >= 0 && o1 >= 0 && o2 >= 0) || (o0 <= 0 && o1 <= 0 && o2 <= 0);
}

double footprint_distance(const std::array<Vec2, 3>& A, const std::array<Vec2, 3>& B) {
  for (int i = 0; i < 3; ++i)
    if (inside_footprint(A[i], B) || inside_footprint(B[i], A)) return 0;
  double d2 = kInf;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const Vec2 a = A[i], b = A[(i + 1) % 3], c = B[j], e = B[(j + 1) % 3];
      const double o1 = cross2(a, b, c), o2 = cross2(a, b, e), o3 = cross2(c, e, a), o4 = cross2(c, e, b);
      if (o1 * o2 < 0 && o3 * o4 < 0) return 0;
      d2 = std::min({d2, distance2_point_segment(a, c, e), distance2_point_segment(b, c, e),
                     distance2_point_segment(c, a, b), distance2_point_segment(e, a, b)});
    }
  return std::sqrt(d2);
}

double point_footprint_distance(Vec2 p, const std::array<Vec2, 3>& T) {
  if (inside_footprint(p, T)) return 0;
  return std::min({point_segment_2d(p, T[0], T[1]), point_segment_2d(p, T[1], T[2]), point_segment_2d(p, T[2], T[0])});
}

}  // namespace

std::string held_triangles_warning(std::size_t held) {
  return std::to_string(held) + " triangle(s) near another object stay held by a contour vertex on the far section";
}

SeparationReport separate_forest(std::vector<SurfaceMesh>& meshes, const SeparationOptions& options,
                                 Progress& progress) {
  const auto start = std::chrono::steady_clock::now();
  SeparationReport report;
  const double delta = options.delta;
  const double min_edge = options.min_edge > 0 ? options.min_edge : delta / 32;
  std::vector<double> planes = options.planes;
  std::sort(planes.begin(), planes.end());
  planes.erase(std::unique(planes.begin(), planes.end()), planes.end());
  std::vector<bool> thin(planes.size(), false);  // slab s = [planes[s], planes[s+1]]
  for (std::size_t s = 0; s + 1 < planes.size(); ++s)
    if (planes[s + 1] - planes[s] <= 1.01 * delta) { thin[s] = true; ++report.thin_slabs; }
  if (report.thin_slabs)
    report.warnings.push_back(std::to_string(report.thin_slabs) +
                              " slab(s) between sections closer than 1.01 delta were not treated: "
                              "no gap of delta fits between sections that close; use a smaller delta");

  std::vector<Work> work(meshes.size());
  {
    Progress quiet;
    quiet.follow_cancellation_of(&progress);
    parallel_for(meshes.size(), options.threads, [&](std::size_t m) {
      Work& w = work[m];
      w.pos = meshes[m].positions();
      w.tri.assign(meshes[m].triangles().begin(), meshes[m].triangles().end());
      for (const Vec3& p : w.pos) w.on_plane.push_back(std::binary_search(planes.begin(), planes.end(), p.z));
      w.build_edges();
    }, quiet);
  }

  struct Tri {
    std::uint32_t mesh, t;
    int slab, facing;  // facing: +1 solid below (graph seen from above), -1 solid above
  };
  // A graph triangle of a treated slab (not a wall, an end cap or in a thin slab), with its
  // slab and facing; false for the others.
  auto classify = [&](std::uint32_t m, std::uint32_t t, Tri& x) {
    const Work& w = work[m];
    const Vec3 a = w.pos[w.tri[t][0]], b = w.pos[w.tri[t][1]], c = w.pos[w.tri[t][2]];
    const Vec3 n = cross(b - a, c - a);
    if (std::abs(n.z) <= 1e-12 * norm(n)) return false;  // wall
    const double cz = (a.z + b.z + c.z) / 3;
    const auto above = std::upper_bound(planes.begin(), planes.end(), cz);
    if (above == planes.begin() || above == planes.end()) return false;  // end caps
    const int slab = static_cast<int>(above - planes.begin()) - 1;
    if (thin[static_cast<std::size_t>(slab)]) return false;
    x = Tri{m, t, slab, n.z > 0 ? +1 : -1};
    return true;
  };
  // The xy box of a triangle grown by δ/2, with `level` as its third coordinate.
  auto level_box = [&](const Tri& x, int level, std::size_t info) {
    const Work& w = work[x.mesh];
    const Vec3 a = w.pos[w.tri[x.t][0]], b = w.pos[w.tri[x.t][1]], c = w.pos[w.tri[x.t][2]];
    double lo[3] = {std::min({a.x, b.x, c.x}) - delta / 2, std::min({a.y, b.y, c.y}) - delta / 2, level - 0.25};
    double hi[3] = {std::max({a.x, b.x, c.x}) + delta / 2, std::max({a.y, b.y, c.y}) + delta / 2, level + 0.25};
    return Box(lo, hi, info);
  };
  // A zone beyond this many pairs would not fit in memory (32 bytes a pair, and more while
  // refining): a clear error instead of the system killing the process.
  const std::size_t max_zone = options.max_zone_pairs;
  auto throw_zone_too_large = [&] {
    throw Error("separating the objects needs more than " + std::to_string(max_zone) +
                " triangle pairs of facing surfaces (objects that touch along most of their boundaries, as "
                "the labels of a segmentation do); separate a part of the series at a time (--window, "
                "--sections, --objects) or skip --separate");
  };
  auto footprint_of = [&](const Tri& q) {
    const Work& w = work[q.mesh];
    std::array<Vec2, 3> f;
    for (int i = 0; i < 3; ++i) f[i] = {w.pos[w.tri[q.t][i]].x, w.pos[w.tri[q.t][i]].y};
    return f;
  };
  // The graph triangles dealt out to groups by a level (a slab or a plane index; negative: left
  // out), with boxes of their xy extent and the level as third coordinate, so that only triangles
  // of one level meet. Levels are independent: groups are searched on every core.
  struct Grouped {
    std::vector<std::vector<Tri>> g, y;    // solid below, solid above
    std::vector<std::vector<Box>> gb, yb;  // their boxes
  };
  auto groups_of = [&](const std::function<int(const Tri&)>& level_of) {
    const std::size_t groups = 2 * parallel_threads(planes.size(), 0);
    Grouped out;
    out.g.resize(groups);
    out.y.resize(groups);
    out.gb.resize(groups);
    out.yb.resize(groups);
    for (std::uint32_t m = 0; m < work.size(); ++m)
      for (std::uint32_t t = 0; t < work[m].tri.size(); ++t) {
        Tri x;
        if (!classify(m, t, x)) continue;
        const int level = level_of(x);
        if (level < 0) continue;
        const std::size_t k = static_cast<std::size_t>(level) % groups;
        auto& tris = x.facing > 0 ? out.g[k] : out.y[k];
        (x.facing > 0 ? out.gb[k] : out.yb[k]).push_back(level_box(x, level, tris.size()));
        tris.push_back(x);
      }
    return out;
  };
  const auto slab_level = [](const Tri& x) { return x.slab; };
  const auto by_triangles = [](const std::pair<Tri, Tri>& p, const std::pair<Tri, Tri>& q) {
    return std::tie(p.first.mesh, p.first.t, p.second.mesh, p.second.t) <
           std::tie(q.first.mesh, q.first.t, q.second.mesh, q.second.t);
  };
  // The pairs (g triangle, y triangle) of different objects whose boxes meet, group by group on
  // every core, that `accept` keeps; appended to `out` group by group.
  auto box_pairs = [&](Grouped grp, const std::function<bool(const Tri&, const Tri&)>& accept,
                       std::vector<std::pair<Tri, Tri>>& out) {
    std::vector<std::vector<std::pair<Tri, Tri>>> found(grp.g.size());
    Progress quiet;
    quiet.follow_cancellation_of(&progress);
    std::atomic<std::size_t> total{out.size()};
    parallel_for(grp.g.size(), 0, [&](std::size_t g) {
      std::size_t calls = 0;
      CGAL::box_intersection_d(grp.gb[g].begin(), grp.gb[g].end(), grp.yb[g].begin(), grp.yb[g].end(),
                               [&](const Box& x, const Box& y) {
        if (++calls % 65536 == 0) quiet.throw_if_cancelled();
        const Tri& u = grp.g[g][x.info()];
        const Tri& d = grp.y[g][y.info()];
        if (u.mesh != d.mesh && accept(u, d)) {
          found[g].push_back({u, d});
          if (++total > max_zone) throw_zone_too_large();
        }
      });
    }, quiet);
    for (auto& f : found) out.insert(out.end(), f.begin(), f.end());
  };
  // One pass: the triangle pairs of different objects, opposite facing, in one slab, whose
  // footprints come within δ.
  auto find_zone = [&](std::vector<std::pair<Tri, Tri>>& zone) {
    zone.clear();
    box_pairs(groups_of(slab_level), [&](const Tri& u, const Tri& d) {
      return footprint_distance(footprint_of(u), footprint_of(d)) < delta;
    }, zone);
    std::sort(zone.begin(), zone.end(), by_triangles);
  };

  // The contour vertex on the far section that holds a zone triangle, if any.
  auto holder = [&](const Tri& q) -> int {
    const Work& w = work[q.mesh];
    const double far = q.facing > 0 ? planes[static_cast<std::size_t>(q.slab) + 1] : planes[static_cast<std::size_t>(q.slab)];
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t v = w.tri[q.t][i];
      if (w.on_plane[v] && w.pos[v].z == far) return i;
    }
    return -1;
  };

  // A zone triangle as the clamps will leave it: vertices off the planes at most δ/2 below the
  // mid-plane (solid below) or at least δ/2 above it (solid above).
  auto clamped = [&](const Tri& q) {
    const Work& w = work[q.mesh];
    const double mid = 0.5 * (planes[static_cast<std::size_t>(q.slab)] + planes[static_cast<std::size_t>(q.slab) + 1]);
    std::array<Vec3, 3> c;
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t v = w.tri[q.t][i];
      c[i] = w.pos[v];
      if (w.on_plane[v]) continue;
      c[i].z = q.facing > 0 ? std::min(c[i].z, mid - delta / 2) : std::max(c[i].z, mid + delta / 2);
    }
    return c;
  };
  auto tri3 = [](const std::array<Vec3, 3>& c) {
    auto p = [](Vec3 v) { return detail::EpickKernel::Point_3(v.x, v.y, v.z); };
    return detail::EpickKernel::Triangle_3(p(c[0]), p(c[1]), p(c[2]));
  };
  auto clamped_distance = [&](const Tri& a, const Tri& b) {
    return std::sqrt(CGAL::to_double(CGAL::squared_distance(tri3(clamped(a)), tri3(clamped(b)))));
  };
  auto current = [&](const Tri& q) {
    const Work& w = work[q.mesh];
    return std::array<Vec3, 3>{w.pos[w.tri[q.t][0]], w.pos[w.tri[q.t][1]], w.pos[w.tri[q.t][2]]};
  };
  auto current_distance = [&](const Tri& a, const Tri& b) {
    return std::sqrt(CGAL::to_double(CGAL::squared_distance(tri3(current(a)), tri3(current(b)))));
  };

  // Pairs across a section plane p: a graph with solid below (g) of one object in the slab under
  // p that touches p, and a graph with solid above (y) of another in the slab over p that touches
  // p, closer than δ in 3-D. Leaving contours at least δ apart on p, each leans over toward the
  // other; as zone pairs they are clamped away from p (g down, y up: both solids shrink) and
  // split at their contour vertices on p like any held triangle, which makes both steep there.
  auto find_cross_plane = [&](std::vector<std::pair<Tri, Tri>>& out) {
    const auto touched_plane = [&](const Tri& x) {  // the plane it must touch, or -1
      const Work& w = work[x.mesh];
      const std::size_t p = static_cast<std::size_t>(x.facing > 0 ? x.slab + 1 : x.slab);
      for (std::uint32_t v : w.tri[x.t])
        if (w.on_plane[v] && w.pos[v].z == planes[p]) return static_cast<int>(p);
      return -1;
    };
    box_pairs(groups_of(touched_plane),
              [&](const Tri& u, const Tri& d) { return current_distance(u, d) < kSplitUntil * delta; }, out);
  };

  progress.begin_stage("Separating objects along z", 1.0);
  std::vector<std::pair<Tri, Tri>> zone;
  find_zone(zone);
  report.zone_pairs = zone.size();
  {
    std::vector<std::pair<Tri, Tri>> cross_plane;
    find_cross_plane(cross_plane);
    std::sort(cross_plane.begin(), cross_plane.end(), by_triangles);
    report.cross_plane_pairs = cross_plane.size();
    zone.insert(zone.end(), cross_plane.begin(), cross_plane.end());
  }
  std::vector<char> settled(zone.size(), 0);
  for (std::size_t round = 0;; ++round) {
    progress.throw_if_cancelled();
    if (round >= options.max_split_rounds) break;
    for (Work& w : work) {
      w.root.clear();
      w.round_start = static_cast<std::uint32_t>(w.tri.size());
    }
    // Edges to split: from each holding contour vertex along the held triangles' other edges.
    // A pair that asked for no split cannot ask later unless one of its triangles is split
    // (the positions do not move before the clamps, and a split replaces the pair by its
    // pieces): it is settled and not looked at again.
    // The decisions only read the meshes: chunks of the zone on every core, each listing its
    // edges; the sets merge them in one order whatever the number of threads.
    const std::size_t chunks = std::max<std::size_t>(1, 4 * parallel_threads(zone.size(), options.threads));
    const std::size_t per_chunk = (zone.size() + chunks - 1) / std::max<std::size_t>(chunks, 1);
    std::vector<std::vector<std::array<std::uint32_t, 3>>> asked_edges(chunks);  // mesh, a, b
    Progress quiet;
    quiet.follow_cancellation_of(&progress);
    parallel_for(chunks, options.threads, [&](std::size_t chunk) {
      const std::size_t end = std::min(zone.size(), (chunk + 1) * per_chunk);
      for (std::size_t i = chunk * per_chunk; i < end; ++i) {
      if (settled[i]) continue;
      const auto& [u, d] = zone[i];
      bool asked = false;
      for (const Tri* q : {&u, &d}) {
        const int h = holder(*q);
        if (h < 0) continue;
        const Work& w = work[q->mesh];
        const std::uint32_t hv = w.tri[q->t][static_cast<std::size_t>(h)];
        // A contour vertex itself within δ of the other footprint cannot be freed by splitting
        // (contours δ apart on the section): leave it to the certificate.
        const Tri& other = q == &u ? d : u;
        const Vec2 hp{w.pos[hv].x, w.pos[hv].y};
        if (q->slab == other.slab) {
          if (point_footprint_distance(hp, footprint_of(other)) < delta) continue;
        } else {
          // Across a plane the other is clamped away from it: what cannot be freed is a holder
          // within δ of the other as clamped.
          const auto oc = clamped(other);
          const detail::EpickKernel::Point_3 hp3(w.pos[hv].x, w.pos[hv].y, w.pos[hv].z);
          if (CGAL::to_double(CGAL::squared_distance(hp3, tri3(oc))) < delta * delta) continue;
        }
        // Split while the two triangles, as the clamps will leave them, are closer than δ. The
        // pieces next to the holding vertex become steeper with each split, tending to a
        // vertical wall at a contour vertex at least δ (in xy) from the other's footprint, so
        // this ends, at the latest when the edges reach min_edge. (Stopping once the footprints
        // were δ/2 apart left walls leaning toward the other near the section: gaps of
        // 0.58-0.99 δ in 725 of excel's 729 pairs below δ.)
        if (clamped_distance(*q, other) >= kSplitUntil * delta) continue;
        for (int k = 1; k <= 2; ++k) {
          const std::uint32_t o = w.tri[q->t][static_cast<std::size_t>((h + k) % 3)];
          if (w.on_plane[o] && w.pos[o].z == w.pos[hv].z) continue;  // a contour edge: never split
          if (norm(w.pos[o] - w.pos[hv]) < min_edge) continue;
          asked_edges[chunk].push_back({q->mesh, std::min(hv, o), std::max(hv, o)});
          asked = true;
        }
      }
      if (!asked) settled[i] = 1;
      }
    }, quiet);
    std::vector<std::set<std::pair<std::uint32_t, std::uint32_t>>> cut(work.size());
    for (const auto& list : asked_edges)
      for (const auto& [m, a, b] : list) cut[m].insert({a, b});
    std::size_t splits = 0;
    for (std::size_t m = 0; m < work.size(); ++m)
      for (const auto& [a, b] : cut[m]) {
        work[m].split(a, b, planes);
        ++splits;
      }
    report.edges_split += splits;
    progress.advance(static_cast<double>(round + 1) / static_cast<double>(options.max_split_rounds + 1));
    if (splits == 0) break;
    // The zone again, from the pairs of last round: a split triangle's pieces can only be close
    // to what the whole was close to. Pairs whose triangles were not split stay where they are
    // (most of them, every round); the pieces of split ones are appended. The zone holds each
    // pair once from the start (one box test per pair) and pieces of different pairs differ,
    // so it needs no sorting: clamps are minima and maxima, whatever the order.
    std::vector<std::unordered_map<std::uint32_t, std::vector<std::uint32_t>>> family(work.size());
    std::vector<std::vector<bool>> was_split(work.size());
    for (std::size_t m = 0; m < work.size(); ++m) {
      if (work[m].root.empty()) continue;
      was_split[m].assign(work[m].round_start, false);
      for (std::uint32_t k = 0; k < work[m].root.size(); ++k) {
        const std::uint32_t r0 = work[m].root[k];
        auto& f = family[m][r0];
        if (f.empty()) f.push_back(r0);
        f.push_back(work[m].round_start + k);
        was_split[m][r0] = true;
      }
    }
    auto split_now = [&](const Tri& q) { return !was_split[q.mesh].empty() && was_split[q.mesh][q.t]; };
    // The pieces of split pairs, chunk by chunk on every core (reads only), appended in chunk
    // order: the zone's order does not depend on the number of threads.
    std::vector<std::vector<std::pair<Tri, Tri>>> chunk_pieces(chunks);
    parallel_for(chunks, options.threads, [&](std::size_t chunk) {
      const std::size_t end = std::min(zone.size(), (chunk + 1) * per_chunk);
      for (std::size_t i = chunk * per_chunk; i < end; ++i) {
        const auto [u, d] = zone[i];
        const bool su = split_now(u), sd = split_now(d);
        if (!su && !sd) continue;
        const std::vector<std::uint32_t> us = su ? family[u.mesh].find(u.t)->second : std::vector<std::uint32_t>{u.t};
        const std::vector<std::uint32_t> ds = sd ? family[d.mesh].find(d.t)->second : std::vector<std::uint32_t>{d.t};
        for (std::uint32_t a : us)
          for (std::uint32_t b : ds) {
            const Tri x{u.mesh, a, u.slab, u.facing}, y{d.mesh, b, d.slab, d.facing};
            const bool close = u.slab == d.slab ? footprint_distance(footprint_of(x), footprint_of(y)) < delta
                                                : current_distance(x, y) < kSplitUntil * delta;
            if (close) chunk_pieces[chunk].push_back({x, y});
          }
      }
    }, quiet);
    std::vector<std::pair<Tri, Tri>> pieces;
    for (auto& c : chunk_pieces) pieces.insert(pieces.end(), c.begin(), c.end());
    std::size_t kept = 0;
    for (std::size_t i = 0; i < zone.size(); ++i) {
      if (split_now(zone[i].first) || split_now(zone[i].second)) continue;
      settled[kept] = settled[i];
      zone[kept++] = zone[i];
    }
    zone.resize(kept);
    if (zone.size() + pieces.size() > max_zone) throw_zone_too_large();
    zone.insert(zone.end(), pieces.begin(), pieces.end());
    settled.resize(kept);
    settled.resize(zone.size(), 0);
  }

  // Clamps: below the mid-plane by δ/2 for graphs with solid below, above it for the others.
  for (Work& w : work) {
    w.ceiling.assign(w.pos.size(), kInf);
    w.floor.assign(w.pos.size(), -kInf);
  }
  std::set<std::pair<std::uint32_t, std::uint32_t>> held;
  for (const auto& [u, d] : zone)
    for (const Tri* q : {&u, &d}) {
      Work& w = work[q->mesh];
      const double z0 = planes[static_cast<std::size_t>(q->slab)], z1 = planes[static_cast<std::size_t>(q->slab) + 1];
      const double mid = 0.5 * (z0 + z1);
      if (holder(*q) >= 0) held.insert({q->mesh, q->t});
      for (std::uint32_t v : w.tri[q->t]) {
        if (w.on_plane[v]) continue;
        if (q->facing > 0) w.ceiling[v] = std::min(w.ceiling[v], mid - delta / 2 * (1 + 1e-6));
        else w.floor[v] = std::max(w.floor[v], mid + delta / 2 * (1 + 1e-6));
      }
    }
  report.held_triangles = held.size();
  // Each mesh is clamped on its own (every core; counts summed in mesh order afterwards).
  struct Moved {
    std::size_t undone = 0, lowered = 0, raised = 0;
    double largest = 0;
  };
  std::vector<Moved> moved_counts(work.size());
  Progress quiet;
  quiet.follow_cancellation_of(&progress);
  parallel_for(work.size(), options.threads, [&](std::size_t m) {
    Work& w = work[m];
    Moved& count = moved_counts[m];
    const std::vector<Vec3> before = w.pos;
    std::vector<char> moved(w.pos.size(), 0);
    for (std::size_t v = 0; v < w.pos.size(); ++v) {
      if (w.ceiling[v] < kInf && w.floor[v] > -kInf) continue;  // both facings: leave it (not expected)
      if (w.pos[v].z > w.ceiling[v]) {
        w.pos[v].z = w.ceiling[v];
        moved[v] = 1;
      } else if (w.pos[v].z < w.floor[v]) {
        w.pos[v].z = w.floor[v];
        moved[v] = 1;
      }
    }
    // Fold guard. z moves cannot turn over a triangle with a proper footprint (its footprint,
    // and so the sign of its normal's z, does not change), but a wall's pieces lie in one
    // vertical plane: where a split edge is shared with a wall, moving the vertex between the
    // pieces can fold one over the other, a self-intersection. Such moves are undone, until none
    // is left.
    for (int pass = 0; pass < 32; ++pass) {
      bool undone = false;
      for (const auto& t : w.tri) {
        if (!moved[t[0]] && !moved[t[1]] && !moved[t[2]]) continue;
        const Vec3 n0 = cross(before[t[1]] - before[t[0]], before[t[2]] - before[t[0]]);
        if (std::abs(n0.z) > 1e-12 * norm(n0)) continue;  // not a wall
        const Vec3 n1 = cross(w.pos[t[1]] - w.pos[t[0]], w.pos[t[2]] - w.pos[t[0]]);
        if (dot(n0, n1) > 0) continue;
        for (std::uint32_t v : t)
          if (moved[v]) {
            w.pos[v] = before[v];
            moved[v] = 0;
            ++count.undone;
            undone = true;
          }
      }
      if (!undone) break;
    }
    for (std::size_t v = 0; v < w.pos.size(); ++v) {
      if (!moved[v]) continue;
      const double dz = w.pos[v].z - before[v].z;
      count.largest = std::max(count.largest, std::abs(dz));
      ++(dz < 0 ? count.lowered : count.raised);
    }
    SurfaceMesh out;
    for (const Vec3& p : w.pos) out.add_vertex(p);
    for (const auto& t : w.tri) out.add_triangle(t[0], t[1], t[2]);
    meshes[m] = std::move(out);
    w = Work{};
  }, quiet);
  for (const Moved& c : moved_counts) {
    report.moves_undone += c.undone;
    report.vertices_lowered += c.lowered;
    report.vertices_raised += c.raised;
    report.largest_move = std::max(report.largest_move, c.largest);
  }
  if (report.held_triangles) report.warnings.push_back(held_triangles_warning(report.held_triangles));
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace um
