#include "algo/contour_tree.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <queue>
#include <thread>
#include <tuple>
#include <unordered_map>

#include "algo/detail/union_find.h"
#include "algo/isosurface.h"
#include "core/errors.h"

namespace um {
namespace {

constexpr std::uint32_t kNone = UINT32_MAX;

/// An unsigned key whose order is the float's order (NaN after +infinity, as the isosurfaces
/// count NaN above every value).
std::uint32_t order_key(float f) {
  if (std::isnan(f)) return UINT32_MAX;
  std::uint32_t u;
  std::memcpy(&u, &f, sizeof u);
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

/// The 14 neighbours of a sample in the Freudenthal triangulation (algo/detail/kuhn.h): +-e for
/// e in {x, y, z, x+y, x+z, y+z, x+y+z}.
struct Neighbours {
  int di[14], dj[14], dk[14];
  Neighbours() {
    int n = 0;
    for (int m = 1; m < 8; ++m)
      for (int s : {1, -1}) {
        di[n] = s * (m & 1);
        dj[n] = s * ((m >> 1) & 1);
        dk[n] = s * ((m >> 2) & 1);
        ++n;
      }
  }
};

std::uint32_t find(std::vector<std::uint32_t>& uf, std::uint32_t x) {
  while (uf[x] != x) x = uf[x] = uf[uf[x]];
  return x;
}

}  // namespace

std::vector<std::uint32_t> ContourTree::arcs_at(double v) const {
  std::vector<std::uint32_t> out;
  for (std::uint32_t a = 0; a < arcs.size(); ++a)
    if (nodes[arcs[a].lower].value < v && nodes[arcs[a].upper].value >= v) out.push_back(a);
  return out;
}

ContourTree compute_contour_tree(const ScalarVolume& volume, const ContourTreeOptions& options, Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::size_t n = volume.num_samples();
  if (n == 0 || volume.values.size() != n)
    throw InvalidInput(volume.source, 0, "the volume has no samples", "give a volume with values");
  if (n >= kNone - 1)
    throw InvalidInput(volume.source, 0, "the volume has more than 2^32 - 2 samples", "crop or downsample it");
  const int nx = volume.dims[0], ny = volume.dims[1], nz = volume.dims[2];
  const Neighbours nb;

  // 1. Ranks: samples sorted by (value, index), on two threads.
  progress.begin_stage("contour tree: sorting", 0.25);
  std::vector<std::uint32_t> order(n);
  {
    std::vector<std::uint64_t> keys(n);
    for (std::size_t i = 0; i < n; ++i)
      keys[i] = (static_cast<std::uint64_t>(order_key(volume.values[i])) << 32) | static_cast<std::uint32_t>(i);
    const std::size_t half = options.threads == 1 ? n : n / 2;
    std::thread other;
    if (half < n) other = std::thread([&] { std::sort(keys.begin() + half, keys.end()); });
    std::sort(keys.begin(), keys.begin() + half);
    if (other.joinable()) other.join();
    progress.throw_if_cancelled();
    std::inplace_merge(keys.begin(), keys.begin() + half, keys.end());
    for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<std::uint32_t>(keys[i]);
  }
  std::vector<std::uint32_t> rank(n);
  for (std::size_t r = 0; r < n; ++r) rank[order[r]] = static_cast<std::uint32_t>(r);
  progress.throw_if_cancelled();

  // Per sample, which of its 14 neighbours rank above it (a pass in memory order, so the sweeps
  // below, which visit samples in value order, do not look up their neighbours' ranks).
  std::vector<std::int64_t> offset(14);
  for (int e = 0; e < 14; ++e)
    offset[e] = nb.di[e] + static_cast<std::int64_t>(nx) * (nb.dj[e] + static_cast<std::int64_t>(ny) * nb.dk[e]);
  std::vector<std::uint16_t> higher(n), present(n);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t v = volume.index(i, j, k);
        std::uint16_t h = 0, in = 0;
        for (int e = 0; e < 14; ++e) {
          const int a = i + nb.di[e], b = j + nb.dj[e], c = k + nb.dk[e];
          if (a < 0 || b < 0 || c < 0 || a >= nx || b >= ny || c >= nz) continue;
          in |= static_cast<std::uint16_t>(1u << e);
          if (rank[static_cast<std::size_t>(static_cast<std::int64_t>(v) + offset[e])] > rank[v])
            h |= static_cast<std::uint16_t>(1u << e);
        }
        higher[v] = h;
        present[v] = in;
      }
  progress.throw_if_cancelled();

  // 2. Join tree (parent: lower) and split tree (parent: higher), with each node's child count
  // and the XOR of its children, which names the child when there is one.
  std::vector<std::uint32_t> jt_parent(n, kNone), jt_xor(n, 0), st_parent(n, kNone), st_xor(n, 0);
  std::vector<std::uint8_t> jt_count(n, 0), st_count(n, 0);
  {
    std::vector<std::uint32_t> uf(n), extreme(n);
    std::vector<std::uint8_t> height(n);  // union by rank: the newest sample is not made the root
    for (int pass = 0; pass < 2; ++pass) {
      progress.begin_stage(pass == 0 ? "contour tree: join tree" : "contour tree: split tree", 0.2);
      const bool join = pass == 0;
      auto& parent = join ? jt_parent : st_parent;
      auto& cxor = join ? jt_xor : st_xor;
      auto& count = join ? jt_count : st_count;
      for (std::size_t i = 0; i < n; ++i) uf[i] = static_cast<std::uint32_t>(i), extreme[i] = static_cast<std::uint32_t>(i);
      std::fill(height.begin(), height.end(), 0);
      for (std::size_t s = 0; s < n; ++s) {
        if ((s & 0xFFFFF) == 0) {
          progress.throw_if_cancelled();
          progress.advance(static_cast<double>(s) / n);
        }
        const std::uint32_t v = join ? order[n - 1 - s] : order[s];
        // The neighbours already swept: above v for the join tree, below it for the split tree.
        unsigned swept = join ? higher[v] : static_cast<std::uint16_t>(present[v] & ~higher[v]);
        for (; swept; swept &= swept - 1) {
          const int e = __builtin_ctz(swept);
          const auto u = static_cast<std::uint32_t>(static_cast<std::int64_t>(v) + offset[e]);
          std::uint32_t ru = find(uf, u), rvv = find(uf, v);
          if (ru == rvv) continue;
          const std::uint32_t child = extreme[ru];
          parent[child] = v;
          cxor[v] ^= child;
          ++count[v];
          if (height[ru] > height[rvv]) std::swap(ru, rvv);
          uf[ru] = rvv;
          if (height[ru] == height[rvv]) ++height[rvv];
          extreme[rvv] = v;
        }
      }
    }
  }

  // 3. Merge: remove upper leaves (no join-tree child, one split-tree child) and lower leaves
  // (the mirror) one by one; each removal is an arc of the augmented contour tree.
  progress.begin_stage("contour tree: merging", 0.2);
  std::vector<std::uint32_t> ct_to(n, kNone);
  std::vector<std::uint32_t> stack;
  auto upper_leaf = [&](std::uint32_t x) { return jt_count[x] == 0 && st_count[x] == 1; };
  auto lower_leaf = [&](std::uint32_t x) { return st_count[x] == 0 && jt_count[x] == 1; };
  for (std::uint32_t x = 0; x < n; ++x)
    if (upper_leaf(x) || lower_leaf(x)) stack.push_back(x);
  std::size_t removed = 0;
  std::vector<std::uint8_t> gone(n, 0);
  while (!stack.empty()) {
    const std::uint32_t x = stack.back();
    stack.pop_back();
    if (gone[x] || removed + 1 >= n) continue;
    std::uint32_t y;
    if (upper_leaf(x)) {
      y = jt_parent[x];
      --jt_count[y];
      jt_xor[y] ^= x;
      const std::uint32_t c = st_xor[x], p = st_parent[x];
      st_parent[c] = p;
      if (p != kNone) st_xor[p] ^= x ^ c;
    } else if (lower_leaf(x)) {
      y = st_parent[x];
      --st_count[y];
      st_xor[y] ^= x;
      const std::uint32_t c = jt_xor[x], p = jt_parent[x];
      jt_parent[c] = p;
      if (p != kNone) jt_xor[p] ^= x ^ c;
    } else {
      continue;  // not a leaf any more; it is pushed again when it becomes one
    }
    ct_to[x] = y;
    gone[x] = 1;
    ++removed;
    if ((removed & 0xFFFFF) == 0) {
      progress.throw_if_cancelled();
      progress.advance(static_cast<double>(removed) / n);
    }
    if (upper_leaf(y) || lower_leaf(y)) stack.push_back(y);
  }
  if (removed + 1 != n)
    throw Error("contour tree: the merge stopped with " + std::to_string(n - removed) +
                " samples left (an internal error; please report the volume)");
  std::vector<std::uint32_t>().swap(jt_xor);
  std::vector<std::uint32_t>().swap(st_xor);
  std::vector<std::uint8_t>().swap(gone);
  std::vector<std::uint16_t>().swap(higher);
  std::vector<std::uint16_t>().swap(present);

  // 4. Reduce to the critical nodes: degrees above and below, each regular sample's one lower
  // neighbour, the lower neighbours of each critical node.
  progress.begin_stage("contour tree: reducing", 0.15);
  std::vector<std::uint8_t>& up = jt_count;  // reused
  std::vector<std::uint8_t>& down = st_count;
  std::fill(up.begin(), up.end(), 0);
  std::fill(down.begin(), down.end(), 0);
  for (std::uint32_t x = 0; x < n; ++x) {
    if (ct_to[x] == kNone) continue;
    const std::uint32_t y = ct_to[x];
    const std::uint32_t hi = rank[x] > rank[y] ? x : y, lo = hi == x ? y : x;
    down[hi] = static_cast<std::uint8_t>(std::min(255, down[hi] + 1));
    up[lo] = static_cast<std::uint8_t>(std::min(255, up[lo] + 1));
  }
  auto critical = [&](std::uint32_t v) { return up[v] != 1 || down[v] != 1; };
  std::vector<std::uint32_t>& lower_of = jt_parent;  // reused: a regular sample's lower neighbour
  std::vector<std::pair<std::uint32_t, std::uint32_t>> critical_lower;  // (critical sample's rank, lower neighbour)
  for (std::uint32_t x = 0; x < n; ++x) {
    if (ct_to[x] == kNone) continue;
    const std::uint32_t y = ct_to[x];
    const std::uint32_t hi = rank[x] > rank[y] ? x : y, lo = hi == x ? y : x;
    if (critical(hi)) critical_lower.emplace_back(rank[hi], lo);
    else lower_of[hi] = lo;
  }
  std::sort(critical_lower.begin(), critical_lower.end(), [&](const auto& a, const auto& b) {
    return a.first != b.first ? a.first < b.first : rank[a.second] > rank[b.second];
  });

  ContourTree tree;
  std::vector<std::uint32_t>& node_of = st_parent;  // reused: sample -> node index
  for (std::size_t r = 0; r < n; ++r) {
    const std::uint32_t v = order[r];
    if (!critical(v)) continue;
    node_of[v] = static_cast<std::uint32_t>(tree.nodes.size());
    ContourTreeNode node;
    node.sample = v;
    node.value = volume.values[v];
    node.kind = up[v] == 0 && down[v] > 0 ? CriticalKind::maximum
                : down[v] == 0            ? CriticalKind::minimum
                : up[v] == 1              ? CriticalKind::join
                : down[v] == 1            ? CriticalKind::split
                                          : CriticalKind::saddle;
    tree.nodes.push_back(node);
  }
  if (options.arc_of_samples) tree.arc_of_sample.assign(n, ContourTree::kNode);
  for (const auto& [hi_rank, first] : critical_lower) {
    std::uint32_t v = first, count = 0;
    const auto arc = static_cast<std::uint32_t>(tree.arcs.size());
    while (!critical(v)) {
      if (options.arc_of_samples) tree.arc_of_sample[v] = arc;
      ++count;
      v = lower_of[v];
    }
    tree.arcs.push_back({node_of[order[hi_rank]], node_of[v], count});
  }
  tree.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return tree;
}

SimplifiedContourTree simplify_contour_tree(const ContourTree& tree, double persistence) {
  const std::size_t n = tree.nodes.size();
  // Working arcs: the tree's, then the joins made while dissolving nodes.
  struct Arc {
    std::uint32_t upper, lower, samples;
    bool alive = true;
  };
  // Each join replaces two arcs by one after a prune, so there are fewer than twice the tree's.
  const std::size_t max_arcs = 2 * tree.arcs.size() + 1;
  std::vector<Arc> arcs;
  arcs.reserve(max_arcs);
  for (const auto& a : tree.arcs) arcs.push_back({a.upper, a.lower, a.samples});
  std::vector<std::vector<std::uint32_t>> at(n);  // live arcs at each node
  for (std::uint32_t a = 0; a < arcs.size(); ++a) {
    at[arcs[a].upper].push_back(a);
    at[arcs[a].lower].push_back(a);
  }
  std::vector<std::uint8_t> alive_node(n, 1);
  std::vector<std::uint32_t> merged_into(max_arcs);  // union of joined arcs (towards the new one)
  for (std::uint32_t a = 0; a < merged_into.size(); ++a) merged_into[a] = a;
  std::vector<std::uint8_t> pruned(max_arcs, 0);
  auto remove_from = [&](std::uint32_t node, std::uint32_t arc) {
    auto& v = at[node];
    v.erase(std::remove(v.begin(), v.end(), arc), v.end());
  };
  auto span = [&](std::uint32_t a) {
    return static_cast<double>(tree.nodes[arcs[a].upper].value) - tree.nodes[arcs[a].lower].value;
  };
  auto is_leaf_arc = [&](std::uint32_t a) { return at[arcs[a].upper].size() == 1 || at[arcs[a].lower].size() == 1; };
  using Entry = std::tuple<double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  for (std::uint32_t a = 0; a < arcs.size(); ++a)
    if (is_leaf_arc(a)) queue.emplace(span(a), a);
  std::size_t live_arcs = arcs.size();
  while (!queue.empty() && live_arcs > 1) {
    const auto [p, a] = queue.top();
    queue.pop();
    if (!arcs[a].alive || !is_leaf_arc(a)) continue;
    if (p >= persistence) break;
    const bool upper_leaf = at[arcs[a].upper].size() == 1;
    const std::uint32_t leaf = upper_leaf ? arcs[a].upper : arcs[a].lower;
    const std::uint32_t saddle = upper_leaf ? arcs[a].lower : arcs[a].upper;
    if (at[saddle].size() < 3) continue;  // its branch is the tree's spine here
    arcs[a].alive = false;
    pruned[a] = 1;
    --live_arcs;
    alive_node[leaf] = 0;
    at[leaf].clear();
    remove_from(saddle, a);
    // A saddle left with one arc above and one below is dissolved: its arcs are joined.
    std::uint32_t above = kNone, below = kNone;
    int n_above = 0, n_below = 0;
    for (std::uint32_t b : at[saddle]) {
      if (arcs[b].lower == saddle) ++n_above, above = b;
      else ++n_below, below = b;
    }
    if (n_above == 1 && n_below == 1) {
      const auto joined = static_cast<std::uint32_t>(arcs.size());
      arcs.push_back({arcs[above].upper, arcs[below].lower, arcs[above].samples + arcs[below].samples + 1});
      merged_into[above] = joined;
      merged_into[below] = joined;
      arcs[above].alive = arcs[below].alive = false;
      --live_arcs;
      remove_from(arcs[above].upper, above);
      remove_from(arcs[below].lower, below);
      at[arcs[joined].upper].push_back(joined);
      at[arcs[joined].lower].push_back(joined);
      alive_node[saddle] = 0;
      at[saddle].clear();
      if (is_leaf_arc(joined)) queue.emplace(span(joined), joined);
    } else {
      for (std::uint32_t b : at[saddle])
        if (is_leaf_arc(b)) queue.emplace(span(b), b);
    }
  }
  SimplifiedContourTree out;
  out.persistence = persistence;
  std::vector<std::uint32_t> node_id(n, kNone);
  for (std::uint32_t i = 0; i < n; ++i)
    if (alive_node[i]) {
      node_id[i] = static_cast<std::uint32_t>(out.nodes.size());
      out.nodes.push_back(tree.nodes[i]);
    }
  std::vector<std::uint32_t> arc_id(arcs.size(), kNone);
  for (std::uint32_t a = 0; a < arcs.size(); ++a)
    if (arcs[a].alive) {
      arc_id[a] = static_cast<std::uint32_t>(out.arcs.size());
      out.arcs.push_back({node_id[arcs[a].upper], node_id[arcs[a].lower], arcs[a].samples});
    }
  // Kinds may change where a saddle lost branches: recompute from the degrees.
  std::vector<int> up(out.nodes.size(), 0), down(out.nodes.size(), 0);
  for (const auto& a : out.arcs) ++down[a.upper], ++up[a.lower];
  for (std::size_t i = 0; i < out.nodes.size(); ++i)
    out.nodes[i].kind = up[i] == 0 && down[i] > 0 ? CriticalKind::maximum
                        : down[i] == 0           ? CriticalKind::minimum
                        : up[i] == 1             ? CriticalKind::join
                        : down[i] == 1           ? CriticalKind::split
                                                 : CriticalKind::saddle;
  out.arc_of_original.resize(tree.arcs.size());
  for (std::uint32_t a = 0; a < tree.arcs.size(); ++a) {
    std::uint32_t r = a;
    while (merged_into[r] != r) r = merged_into[r];
    out.arc_of_original[a] = pruned[a] || !arcs[r].alive ? SimplifiedContourTree::kPruned : arc_id[r];
  }
  return out;
}

std::vector<std::uint32_t> arcs_of_components(const ContourTree& tree, const ScalarVolume& volume,
                                              const Isosurface& surface, double value) {
  std::vector<std::uint32_t> out(surface.components, kNoArc);
  if (tree.arc_of_sample.size() != volume.num_samples() || surface.vertex_edge.size() != surface.mesh.num_vertices() ||
      surface.component_of_triangle.size() != surface.mesh.num_triangles())
    return out;
  auto spans = [&](std::uint32_t arc) {
    return arc != ContourTree::kNode && tree.nodes[tree.arcs[arc].lower].value < value &&
           tree.nodes[tree.arcs[arc].upper].value >= value;
  };
  // For the edges whose ends' arcs do not span the value: nodes by sample, arcs below each node.
  std::unordered_map<std::uint32_t, std::uint32_t> node_of;
  std::vector<std::vector<std::uint32_t>> below_node;
  auto prepare = [&] {
    if (!below_node.empty()) return;
    for (std::uint32_t i = 0; i < tree.nodes.size(); ++i) node_of.emplace(tree.nodes[i].sample, i);
    below_node.resize(tree.nodes.size());
    for (std::uint32_t a = 0; a < tree.arcs.size(); ++a) below_node[tree.arcs[a].upper].push_back(a);
  };
  // The edge's image in the tree is the monotone path from the lower sample's point up to the
  // upper one's: the contour at `value` is on the arc of that path that spans it.
  auto resolve = [&](std::uint32_t lo_sample, std::uint32_t hi_sample) -> std::uint32_t {
    const std::uint32_t a_lo = tree.arc_of_sample[lo_sample], a_hi = tree.arc_of_sample[hi_sample];
    if (spans(a_lo)) return a_lo;
    if (spans(a_hi)) return a_hi;
    prepare();
    const std::uint32_t from = a_lo == ContourTree::kNode ? node_of.at(lo_sample) : tree.arcs[a_lo].upper;
    const std::uint32_t to = a_hi == ContourTree::kNode ? node_of.at(hi_sample) : tree.arcs[a_hi].lower;
    // Down from `to` to `from` (a tree: the one path), never below `from`'s value.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> stack{{to, kNoArc}};  // node, arc taken to it
    std::unordered_map<std::uint32_t, std::uint32_t> reached_by;  // node -> arc
    while (!stack.empty()) {
      const auto [node, via] = stack.back();
      stack.pop_back();
      if (via != kNoArc) reached_by[node] = via;
      if (node == from) {
        for (std::uint32_t x = from; x != to;) {
          const std::uint32_t arc = reached_by.at(x);
          if (spans(arc)) return arc;
          x = tree.arcs[arc].upper;
        }
        return kNoArc;
      }
      for (std::uint32_t arc : below_node[node]) {
        const std::uint32_t next = tree.arcs[arc].lower;
        if (next >= from) stack.emplace_back(next, arc);  // nodes are numbered in value order
      }
    }
    return kNoArc;
  };
  std::size_t left = out.size();
  const auto& tris = surface.mesh.triangles();
  for (std::size_t t = 0; t < tris.size() && left > 0; ++t) {
    std::uint32_t& arc = out[surface.component_of_triangle[t]];
    if (arc != kNoArc) continue;
    for (std::uint32_t v : tris[t]) {
      const std::uint64_t e = surface.vertex_edge[v];
      if (e == UINT64_MAX) continue;
      arc = resolve(static_cast<std::uint32_t>(e >> 32), static_cast<std::uint32_t>(e & 0xFFFFFFFFu));
      if (arc != kNoArc) {
        --left;
        break;
      }
    }
  }
  return out;
}

}  // namespace um
