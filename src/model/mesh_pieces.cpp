#include "model/mesh_pieces.h"

#include <algorithm>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>

namespace um {

MeshPieces MeshPieces::of(const SurfaceMesh& mesh) {
  MeshPieces p;
  p.count = 1;
  // An aliasing pointer that owns nothing: the caller keeps the mesh.
  p.read = [&mesh](std::size_t) { return std::shared_ptr<const SurfaceMesh>(std::shared_ptr<void>(), &mesh); };
  return p;
}

namespace {
double weld_plane(const MeshPieces& p, std::size_t k) {
  return k > 0 && k < p.weld_z.size() ? p.weld_z[k] : std::numeric_limits<double>::quiet_NaN();
}
}  // namespace

WeldedPieces::WeldedPieces(MeshPieces pieces) : pieces_(std::move(pieces)), numbering_(pieces_.count) {
  // The vertices of the previous piece on the plane it shares with this one, by exact position.
  std::map<std::tuple<double, double, double>, std::uint32_t> previous_plane;
  for (std::size_t k = 0; k < pieces_.count; ++k) {
    const std::shared_ptr<const SurfaceMesh> p = pieces_.read(k);
    Numbering& n = numbering_[k];
    n.first_vertex = static_cast<std::uint32_t>(vertices_);
    n.first_triangle = static_cast<std::uint32_t>(triangles_);
    n.read_vertices = p->num_vertices();
    n.read_triangles = p->num_triangles();
    const double plane = weld_plane(pieces_, k);
    const double next_plane = weld_plane(pieces_, k + 1);
    std::vector<std::uint32_t> global(p->num_vertices());
    for (std::uint32_t v = 0; v < p->num_vertices(); ++v) {
      const Vec3& q = p->positions()[v];
      n.box.extend(q);
      const auto it = q.z == plane ? previous_plane.find({q.x, q.y, q.z}) : previous_plane.end();
      if (it != previous_plane.end()) {
        global[v] = it->second;
        n.welded.emplace_back(v, it->second);
        numbering_[k - 1].exported.push_back(it->second);
      } else {
        global[v] = static_cast<std::uint32_t>(vertices_++);
      }
    }
    if (k > 0) {
      auto& e = numbering_[k - 1].exported;
      std::sort(e.begin(), e.end());
      e.erase(std::unique(e.begin(), e.end()), e.end());
    }
    triangles_ += p->num_triangles();
    if (vertices_ > UINT32_MAX || triangles_ > UINT32_MAX)
      throw std::length_error("welded pieces: more than 2^32 vertices or triangles");
    previous_plane.clear();
    if (!std::isnan(next_plane))
      for (std::uint32_t v = 0; v < p->num_vertices(); ++v) {
        const Vec3& q = p->positions()[v];
        if (q.z == next_plane) previous_plane.emplace(std::make_tuple(q.x, q.y, q.z), global[v]);
      }
  }
}

WeldedPiece WeldedPieces::piece(std::size_t k) const {
  const Numbering& n = numbering_.at(k);
  WeldedPiece w;
  w.source = pieces_.read(k);
  if (w.source->num_vertices() != n.read_vertices || w.source->num_triangles() != n.read_triangles)
    throw std::runtime_error("piece " + std::to_string(k) + " changed since it was first read (" +
                             std::to_string(n.read_triangles) + " triangles then, " +
                             std::to_string(w.source->num_triangles()) + " now): was its file replaced?");
  w.first_triangle = n.first_triangle;
  w.first_new_vertex = n.first_vertex;
  const std::size_t nv = w.source->num_vertices();
  if (!n.welded.empty()) {
    // Globals of the piece as read, then local numbers: one per distinct global.
    std::vector<std::uint32_t> global(nv);
    std::uint32_t next = n.first_vertex;
    std::size_t wi = 0;
    for (std::uint32_t v = 0; v < nv; ++v)
      global[v] = wi < n.welded.size() && n.welded[wi].first == v ? n.welded[wi++].second : next++;
    std::vector<std::uint32_t> welded_globals;
    for (const auto& [v, g] : n.welded) welded_globals.push_back(g);
    std::sort(welded_globals.begin(), welded_globals.end());
    w.compact_ = std::adjacent_find(welded_globals.begin(), welded_globals.end()) != welded_globals.end();
    if (!w.compact_) {
      w.global_ = std::move(global);
    } else {
      std::map<std::uint32_t, std::uint32_t> local_of_welded;
      std::vector<std::uint32_t> local(nv);
      for (std::uint32_t v = 0; v < nv; ++v) {
        if (global[v] < n.first_vertex) {
          const auto [it, fresh] = local_of_welded.emplace(global[v], static_cast<std::uint32_t>(w.positions_.size()));
          local[v] = it->second;
          if (!fresh) continue;
        } else {
          local[v] = static_cast<std::uint32_t>(w.positions_.size());
        }
        w.positions_.push_back(w.source->positions()[v]);
        w.global_.push_back(global[v]);
      }
      w.triangles_.reserve(w.source->num_triangles());
      for (const auto& t : w.source->triangles()) w.triangles_.push_back({local[t[0]], local[t[1]], local[t[2]]});
    }
  }
  if (!n.exported.empty()) {
    w.exported_.assign(w.num_vertices(), 0);
    for (std::uint32_t v = 0; v < w.num_vertices(); ++v)
      w.exported_[v] = std::binary_search(n.exported.begin(), n.exported.end(), w.global(v));
  }
  return w;
}

SurfaceMesh weld_pieces(const WeldedPieces& pieces) {
  SurfaceMesh m;
  m.reserve(pieces.vertices(), pieces.triangles());
  for (std::size_t k = 0; k < pieces.count(); ++k) {
    const WeldedPiece p = pieces.piece(k);
    for (std::uint32_t v = 0; v < p.num_vertices(); ++v)
      if (!p.imported(v)) m.add_vertex(p.positions()[v]);
    std::vector<SurfaceMesh::Triangle> t;
    t.reserve(p.triangles().size());
    for (const auto& tri : p.triangles()) t.push_back({p.global(tri[0]), p.global(tri[1]), p.global(tri[2])});
    m.add_triangles(t.data(), t.data() + t.size());
  }
  return m;
}

std::pair<double, double> area_and_volume(const WeldedPieces& pieces) {
  double a = 0, v = 0;
  bool have_origin = false;
  Vec3 o{};
  for (std::size_t k = 0; k < pieces.count(); ++k) {
    const WeldedPiece p = pieces.piece(k);
    const auto& P = p.positions();
    if (!have_origin && !P.empty()) {
      o = P[0];
      have_origin = true;
    }
    for (const auto& t : p.triangles()) {
      a += 0.5 * norm(cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]));
      v += dot(P[t[0]] - o, cross(P[t[1]] - o, P[t[2]] - o));
    }
  }
  return {a, have_origin ? v / 6.0 : 0.0};
}

}  // namespace um
