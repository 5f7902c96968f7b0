#include "algo/ecs.h"

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/corefinement.h>
#include <CGAL/Side_of_triangle_mesh.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <tuple>

#include "algo/detail/cgal_surface_mesh.h"
#include "algo/detail/union_find.h"
#include "core/errors.h"

namespace um {

namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using EK = CGAL::Exact_predicates_exact_constructions_kernel;
using EMesh = CGAL::Surface_mesh<EK::Point_3>;
using EV = EMesh::Vertex_index;
using EF = EMesh::Face_index;

EMesh box_emesh(const EcsBox& b) {
  EMesh m;
  EV v[8];
  for (int i = 0; i < 8; ++i)
    v[i] = m.add_vertex(EK::Point_3(i & 1 ? b.hi.x : b.lo.x, i & 2 ? b.hi.y : b.lo.y, i & 4 ? b.hi.z : b.lo.z));
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (const auto& q : quads) {  // x-, x+, y-, y+, z-, z+ (outward)
    m.add_face(v[q[0]], v[q[1]], v[q[2]]);
    m.add_face(v[q[0]], v[q[2]], v[q[3]]);
  }
  return m;
}

Vec3 to_vec(const EK::Point_3& p) { return {CGAL::to_double(p.x()), CGAL::to_double(p.y()), CGAL::to_double(p.z())}; }

/// Which box face a triangle of the box mesh lies on (0..5), from its exact corners.
int box_face_of(const EMesh& m, EF f, const EcsBox& b) {
  std::array<EK::Point_3, 3> p;
  int k = 0;
  for (EV v : m.vertices_around_face(m.halfedge(f))) p[k++] = m.point(v);
  const double lo[3] = {b.lo.x, b.lo.y, b.lo.z}, hi[3] = {b.hi.x, b.hi.y, b.hi.z};
  for (int axis = 0; axis < 3; ++axis) {
    auto c = [&](int i) { return p[i][axis]; };
    if (c(0) == lo[axis] && c(1) == lo[axis] && c(2) == lo[axis]) return 2 * axis;
    if (c(0) == hi[axis] && c(1) == hi[axis] && c(2) == hi[axis]) return 2 * axis + 1;
  }
  return -1;
}

EK::Point_3 centroid(const EMesh& m, EF f) {
  std::array<EK::Point_3, 3> p;
  int k = 0;
  for (EV v : m.vertices_around_face(m.halfedge(f))) p[k++] = m.point(v);
  return CGAL::centroid(p[0], p[1], p[2]);
}

/// Collects triangles into double meshes with vertices shared by exact position.
class Assembler {
 public:
  std::uint32_t vertex(const EK::Point_3& p) {
    const Vec3 v = to_vec(p);
    const auto key = std::make_tuple(v.x, v.y, v.z);
    auto it = index_.find(key);
    if (it != index_.end()) return it->second;
    positions_.push_back(v);
    return index_[key] = static_cast<std::uint32_t>(positions_.size() - 1);
  }
  /// Adds face f of m to `out` (reversed when asked), with its vertices numbered per output.
  void add(const EMesh& m, EF f, bool reversed, SurfaceMesh& out, std::map<std::uint32_t, std::uint32_t>& local) {
    std::uint32_t c[3];
    int k = 0;
    for (EV v : m.vertices_around_face(m.halfedge(f))) {
      const std::uint32_t g = vertex(m.point(v));
      auto it = local.find(g);
      if (it == local.end()) it = local.emplace(g, out.add_vertex(positions_[g])).first;
      c[k++] = it->second;
    }
    if (reversed) std::swap(c[1], c[2]);
    out.add_triangle(c[0], c[1], c[2]);
  }

 private:
  std::map<std::tuple<double, double, double>, std::uint32_t> index_;
  std::vector<Vec3> positions_;
};

}  // namespace

const std::array<const char*, 6>& ecs_box_face_names() {
  static const std::array<const char*, 6> names{"box_xmin", "box_xmax", "box_ymin", "box_ymax", "box_zmin", "box_zmax"};
  return names;
}

double EcsResult::volume_mismatch() const {
  return box_volume > 0 ? std::abs(box_volume - (ecs_volume + objects_volume)) / box_volume : 0;
}

EcsResult extracellular_space(const std::vector<const SurfaceMesh*>& objects, const EcsBox& box, Progress& progress) {
  if (!(box.lo.x < box.hi.x && box.lo.y < box.hi.y && box.lo.z < box.hi.z))
    throw InvalidInput("", 0, "the box is empty", "give --box X0,Y0,Z0,X1,Y1,Z1 with X0 < X1, Y0 < Y1 and Z0 < Z1");
  EcsResult out;
  progress.set_total_weight(4);
  progress.begin_stage("collecting the objects in the box", 0.5);
  // All objects that reach into the box, as one exact mesh; each vertex knows its object.
  EMesh objs;
  auto owner = objs.add_property_map<EV, int>("v:um_owner", -1).first;
  for (std::size_t k = 0; k < objects.size(); ++k) {
    const Box3 b = objects[k]->bounding_box();
    if (b.hi.x < box.lo.x || b.lo.x > box.hi.x || b.hi.y < box.lo.y || b.lo.y > box.hi.y || b.hi.z < box.lo.z ||
        b.lo.z > box.hi.z) {
      out.outside.push_back(static_cast<int>(k));
      continue;
    }
    std::vector<EV> vs;
    for (const Vec3& p : objects[k]->positions()) {
      vs.push_back(objs.add_vertex(EK::Point_3(p.x, p.y, p.z)));
      owner[vs.back()] = static_cast<int>(k);
    }
    for (const auto& t : objects[k]->triangles())
      if (objs.add_face(vs[t[0]], vs[t[1]], vs[t[2]]) == EMesh::null_face())
        throw InvalidInput("", 0, "object " + std::to_string(k + 1) + " is not manifold", "repair it first (ultramesh-cli repair)");
  }
  EMesh boxm = box_emesh(box);
  progress.throw_if_cancelled();

  progress.begin_stage("corefining the box and the objects", 2);
  auto box_cut = boxm.add_property_map<EMesh::Edge_index, bool>("e:um_cut", false).first;
  auto obj_cut = objs.add_property_map<EMesh::Edge_index, bool>("e:um_cut", false).first;
  PMP::corefine(boxm, objs, CGAL::parameters::edge_is_constrained_map(box_cut),
                CGAL::parameters::edge_is_constrained_map(obj_cut));
  progress.throw_if_cancelled();

  progress.begin_stage("classifying and assembling", 1.5);
  // Patches between cut edges lie wholly inside or outside the other mesh: one exact side
  // test per patch.
  auto box_patch = boxm.add_property_map<EF, std::size_t>("f:um_patch", 0).first;
  auto obj_patch = objs.add_property_map<EF, std::size_t>("f:um_patch", 0).first;
  const std::size_t nbp = PMP::connected_components(boxm, box_patch, CGAL::parameters::edge_is_constrained_map(box_cut));
  const std::size_t nop = PMP::connected_components(objs, obj_patch, CGAL::parameters::edge_is_constrained_map(obj_cut));
  // Each object face's object: the owner of an original vertex of its connected component.
  auto obj_cc = objs.add_property_map<EF, std::size_t>("f:um_cc", 0).first;
  const std::size_t ncc = PMP::connected_components(objs, obj_cc);
  std::vector<int> cc_owner(ncc, -1);
  for (EF f : objs.faces())
    if (cc_owner[obj_cc[f]] < 0)
      for (EV v : objs.vertices_around_face(objs.halfedge(f)))
        if (owner[v] >= 0) cc_owner[obj_cc[f]] = owner[v];

  CGAL::Side_of_triangle_mesh<EMesh, EK> inside_objects(objs), inside_box(boxm);
  std::vector<int> box_patch_side(nbp, 2), obj_patch_side(nop, 2);  // 2: not yet
  std::vector<int> box_patch_object(nbp, -1);
  // Inside (1) or outside (0) the other mesh, per patch; an exact tie means coplanar pieces.
  auto classify = [](const EMesh& m, const auto& patch, auto& side_of_other, std::vector<int>& sides) {
    for (EF f : m.faces()) {
      int& s = sides[patch[f]];
      if (s != 2) continue;
      const CGAL::Bounded_side side = side_of_other(centroid(m, f));
      if (side == CGAL::ON_BOUNDARY)
        throw InvalidInput("", 0, "an object's surface lies on a face of the box",
                           "move the box a little so that no object surface is flat on one of its faces");
      s = side == CGAL::ON_BOUNDED_SIDE ? 1 : 0;
    }
  };
  classify(boxm, box_patch, inside_objects, box_patch_side);
  classify(objs, obj_patch, inside_box, obj_patch_side);
  progress.throw_if_cancelled();
  // A box patch inside the objects belongs to the object it cuts: its boundary runs along the
  // intersection curve, whose vertices the object's mesh has too (same exact position).
  std::map<std::tuple<double, double, double>, int> curve_owner;
  for (auto e : objs.edges())
    if (obj_cut[e])
      for (EV v : {objs.source(objs.halfedge(e)), objs.target(objs.halfedge(e))}) {
        const Vec3 p = to_vec(objs.point(v));
        for (EF g : objs.faces_around_target(objs.halfedge(v)))
          if (g != EMesh::null_face()) curve_owner[{p.x, p.y, p.z}] = cc_owner[obj_cc[g]];
      }
  for (EF f : boxm.faces()) {
    if (box_patch_side[box_patch[f]] != 1 || box_patch_object[box_patch[f]] >= 0) continue;
    for (EV v : boxm.vertices_around_face(boxm.halfedge(f))) {
      const Vec3 p = to_vec(boxm.point(v));
      auto it = curve_owner.find({p.x, p.y, p.z});
      if (it != curve_owner.end()) {
        box_patch_object[box_patch[f]] = it->second;
        break;
      }
    }
  }
  // A patch with no vertex on the curve (the whole box inside one object): the exact side test
  // against each object alone.
  std::vector<std::vector<EF>> faces_of_object(objects.size());
  for (EF f : objs.faces()) faces_of_object[cc_owner[obj_cc[f]]].push_back(f);

  Assembler assemble;
  std::map<std::uint32_t, std::uint32_t> ecs_local;
  std::vector<std::map<std::uint32_t, std::uint32_t>> obj_local(objects.size());
  std::vector<SurfaceMesh> clipped(objects.size());
  std::vector<std::vector<std::int32_t>> clipped_region(objects.size());
  for (EF f : boxm.faces()) {
    const int face = box_face_of(boxm, f, box);
    if (box_patch_side[box_patch[f]] == 0) {
      assemble.add(boxm, f, false, out.ecs, ecs_local);
      out.ecs_region.push_back(face);
    } else {
      int& k = box_patch_object[box_patch[f]];
      if (k < 0) {
        const EK::Point_3 c = centroid(boxm, f);
        for (std::size_t j = 0; j < objects.size() && k < 0; ++j) {
          if (faces_of_object[j].empty()) continue;
          EMesh one;
          std::map<EV, EV> map;
          for (EF g : faces_of_object[j]) {
            EV c3[3];
            int n = 0;
            for (EV v : objs.vertices_around_face(objs.halfedge(g))) {
              auto it = map.find(v);
              if (it == map.end()) it = map.emplace(v, one.add_vertex(objs.point(v))).first;
              c3[n++] = it->second;
            }
            one.add_face(c3[0], c3[1], c3[2]);
          }
          if (CGAL::Side_of_triangle_mesh<EMesh, EK>(one)(c) == CGAL::ON_BOUNDED_SIDE) k = static_cast<int>(j);
        }
        if (k < 0) throw std::runtime_error("ECS: a box patch inside the objects belongs to none of them");
      }
      assemble.add(boxm, f, false, clipped[k], obj_local[k]);
      clipped_region[k].push_back(1 + face);
    }
  }
  for (EF f : objs.faces()) {
    if (obj_patch_side[obj_patch[f]] != 1) continue;
    const int k = cc_owner[obj_cc[f]];
    assemble.add(objs, f, true, out.ecs, ecs_local);  // the wall faces into the object
    out.ecs_region.push_back(kEcsFirstWall + k);
    assemble.add(objs, f, false, clipped[k], obj_local[k]);
    clipped_region[k].push_back(0);
  }
  for (std::size_t k = 0; k < objects.size(); ++k) {
    if (clipped[k].num_triangles() == 0) {
      if (std::find(out.outside.begin(), out.outside.end(), static_cast<int>(k)) == out.outside.end())
        out.outside.push_back(static_cast<int>(k));
      continue;
    }
    out.object_of.push_back(static_cast<int>(k));
    out.objects_volume += clipped[k].signed_volume();
    out.clipped.push_back(std::move(clipped[k]));
    out.clipped_region.push_back(std::move(clipped_region[k]));
  }
  std::sort(out.outside.begin(), out.outside.end());
  out.box_volume = (box.hi.x - box.lo.x) * (box.hi.y - box.lo.y) * (box.hi.z - box.lo.z);
  out.ecs_volume = out.ecs.signed_volume();
  return out;
}

Vec3 point_inside(const SurfaceMesh& mesh) {
  const detail::CgalSurfaceMesh sm = detail::to_cgal(mesh);
  CGAL::Side_of_triangle_mesh<detail::CgalSurfaceMesh, detail::CgalKernel> side(sm);
  std::vector<std::pair<double, std::size_t>> by_area;
  const auto& P = mesh.positions();
  for (std::size_t i = 0; i < mesh.num_triangles(); ++i) {
    const auto& t = mesh.triangles()[i];
    by_area.push_back({-norm(cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]])), i});
  }
  std::sort(by_area.begin(), by_area.end());
  for (std::size_t r = 0; r < std::min<std::size_t>(by_area.size(), 32); ++r) {
    const auto& t = mesh.triangles()[by_area[r].second];
    const Vec3 n = cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]);
    const double len = norm(n);
    if (!(len > 0)) continue;
    const Vec3 c = (1.0 / 3.0) * (P[t[0]] + P[t[1]] + P[t[2]]);
    double step = 0.1 * std::sqrt(0.5 * len);
    for (int k = 0; k < 30; ++k, step *= 0.5) {
      const Vec3 q = c - (step / len) * n;  // inward: against the outward normal
      if (side(detail::CgalPoint(q.x, q.y, q.z)) == CGAL::ON_BOUNDED_SIDE) return q;
    }
  }
  throw std::runtime_error("no point found strictly inside the mesh");
}

std::vector<Vec3> points_inside_each_piece(const SurfaceMesh& mesh) {
  // Components by shared vertices.
  detail::UnionFind sets(mesh.num_vertices());
  for (const auto& t : mesh.triangles()) {
    sets.unite(t[0], t[1]);
    sets.unite(t[0], t[2]);
  }
  std::map<std::uint32_t, SurfaceMesh> pieces;
  std::map<std::uint32_t, std::map<std::uint32_t, std::uint32_t>> local;
  for (const auto& t : mesh.triangles()) {
    const std::uint32_t r = static_cast<std::uint32_t>(sets.find(t[0]));
    SurfaceMesh& piece = pieces[r];
    auto& index = local[r];
    std::uint32_t c[3];
    for (int k = 0; k < 3; ++k) {
      auto it = index.find(t[k]);
      if (it == index.end()) it = index.emplace(t[k], piece.add_vertex(mesh.positions()[t[k]])).first;
      c[k] = it->second;
    }
    piece.add_triangle(c[0], c[1], c[2]);
  }
  std::vector<Vec3> out;
  for (const auto& [r, piece] : pieces)
    if (piece.signed_volume() > 0) out.push_back(point_inside(piece));
  return out;
}

bool contains_point(const SurfaceMesh& mesh, const Vec3& p) {
  const detail::CgalSurfaceMesh sm = detail::to_cgal(mesh);
  CGAL::Side_of_triangle_mesh<detail::CgalSurfaceMesh, detail::CgalKernel> side(sm);
  return side(detail::CgalPoint(p.x, p.y, p.z)) == CGAL::ON_BOUNDED_SIDE;
}

}  // namespace um
