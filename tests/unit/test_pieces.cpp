// A surface held as pieces cut at planes (an object reconstructed in blocks): the welded surface,
// and the certificate made piece by piece against the one of the welded surface, over a corpus
// of good and broken surfaces whose defects sit on, across and away from the cut planes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <memory>

#include "algo/contour_reproduction.h"
#include "algo/mesh_quality.h"
#include "algo/phantom.h"
#include "algo/tiler.h"
#include "algo/verify.h"
#include "io/mesh_io.h"
#include "io/text_scan.h"
#include "core/errors.h"
#include "ops/export.h"
#include "test_support.h"
#include "implicit_mesh.h"
#include "model/mesh_pieces.h"

namespace um {
namespace {

constexpr double kTau = 6.283185307179586;

/// A closed tube of `around` vertices per ring on levels z = z0 .. z0 + levels (one apart),
/// radius r, centre (cx, cy), capped by fans to a centre vertex on the first and last level;
/// outward unless `inward`. Returns the first vertex of the tube.
std::uint32_t add_tube(SurfaceMesh& m, double cx, double cy, double r, double z0, int levels, int around,
                       bool inward = false) {
  const std::uint32_t first = static_cast<std::uint32_t>(m.num_vertices());
  for (int l = 0; l <= levels; ++l)
    for (int i = 0; i < around; ++i)
      m.add_vertex({cx + r * std::cos(kTau * i / around), cy + r * std::sin(kTau * i / around), z0 + l});
  const std::uint32_t bottom = m.add_vertex({cx, cy, z0}), top = m.add_vertex({cx, cy, z0 + levels});
  auto v = [&](int l, int i) { return first + static_cast<std::uint32_t>(l * around + (i % around)); };
  auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    inward ? m.add_triangle(a, c, b) : m.add_triangle(a, b, c);
  };
  for (int i = 0; i < around; ++i) tri(bottom, v(0, i + 1), v(0, i));
  for (int l = 0; l < levels; ++l)
    for (int i = 0; i < around; ++i) {
      tri(v(l, i), v(l, i + 1), v(l + 1, i + 1));
      tri(v(l, i), v(l + 1, i + 1), v(l + 1, i));
    }
  for (int i = 0; i < around; ++i) tri(top, v(levels, i), v(levels, i + 1));
  return first;
}

/// The mesh cut at `planes` (increasing): each triangle goes to the piece its centroid is in,
/// with the vertices it uses (in the mesh's order); consecutive pieces weld on the plane
/// between them unless `unjoined` names the piece.
struct CutMesh {
  std::vector<std::shared_ptr<const SurfaceMesh>> parts;
  MeshPieces pieces;
};
CutMesh cut(const SurfaceMesh& m, const std::vector<double>& planes, int unjoined = -1) {
  CutMesh out;
  const std::size_t n = planes.size() + 1;
  std::vector<std::vector<std::uint32_t>> tris(n);
  const auto& P = m.positions();
  auto piece_of = [&](double z) {
    std::size_t k = 0;
    while (k < planes.size() && planes[k] < z) ++k;
    return k;
  };
  std::vector<char> any_triangle(m.num_vertices(), 0);
  for (std::uint32_t f = 0; f < m.num_triangles(); ++f) {
    const auto& t = m.triangles()[f];
    for (std::uint32_t v : t) any_triangle[v] = 1;
    tris[piece_of((P[t[0]].z + P[t[1]].z + P[t[2]].z) / 3)].push_back(f);
  }
  for (std::size_t k = 0; k < n; ++k) {
    auto part = std::make_shared<SurfaceMesh>();
    std::vector<std::uint32_t> local(m.num_vertices(), UINT32_MAX);
    std::vector<char> used(m.num_vertices(), 0);
    for (std::uint32_t f : tris[k])
      for (std::uint32_t v : m.triangles()[f]) used[v] = 1;
    for (std::uint32_t v = 0; v < m.num_vertices(); ++v)
      if (!any_triangle[v] && piece_of(P[v].z) == k) used[v] = 1;  // an isolated vertex, where it lies
    for (std::uint32_t v = 0; v < m.num_vertices(); ++v)
      if (used[v]) local[v] = part->add_vertex(P[v]);
    for (std::uint32_t f : tris[k]) {
      const auto& t = m.triangles()[f];
      part->add_triangle(local[t[0]], local[t[1]], local[t[2]]);
    }
    out.parts.push_back(part);
  }
  out.pieces.count = n;
  out.pieces.weld_z.assign(n, std::nan(""));
  for (std::size_t k = 1; k < n; ++k)
    if (static_cast<int>(k) != unjoined) out.pieces.weld_z[k] = planes[k - 1];
  auto parts = out.parts;
  out.pieces.read = [parts](std::size_t k) { return parts.at(k); };
  return out;
}

void expect_same(const MeshCertificate& a, const MeshCertificate& b, const std::string& what) {
  SCOPED_TRACE(what);
  EXPECT_EQ(a.closed, b.closed);
  EXPECT_EQ(a.manifold, b.manifold);
  EXPECT_EQ(a.oriented_outward, b.oriented_outward);
  EXPECT_EQ(a.self_intersection_free, b.self_intersection_free);
  EXPECT_EQ(a.triangles, b.triangles);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.boundary_edges, b.boundary_edges);
  EXPECT_EQ(a.non_manifold_edges, b.non_manifold_edges);
  EXPECT_EQ(a.non_manifold_vertices, b.non_manifold_vertices);
  EXPECT_EQ(a.inconsistent_edges, b.inconsistent_edges);
  EXPECT_EQ(a.degenerate_triangles, b.degenerate_triangles);
  EXPECT_EQ(a.self_intersecting_pairs, b.self_intersecting_pairs);
  EXPECT_EQ(a.components, b.components);
  EXPECT_EQ(a.isolated_vertices, b.isolated_vertices);
  EXPECT_EQ(a.genus, b.genus);
  EXPECT_EQ(a.area, b.area);      // summed in the same order
  EXPECT_EQ(a.volume, b.volume);  // summed in the same order
  EXPECT_EQ(a.min_angle_deg, b.min_angle_deg);
  EXPECT_EQ(a.max_angle_deg, b.max_angle_deg);
  EXPECT_EQ(a.intersecting_pairs, b.intersecting_pairs);
  EXPECT_EQ(a.problems, b.problems);
}

/// The certificate of the pieces is the welded surface's; returns it.
MeshCertificate check_pieces(const CutMesh& c, const std::string& what) {
  Progress p;
  const WeldedPieces welded(c.pieces);
  const SurfaceMesh whole = weld_pieces(welded);
  EXPECT_EQ(whole.num_vertices(), welded.vertices());
  EXPECT_EQ(whole.num_triangles(), welded.triangles());
  const MeshCertificate pieces = certify_mesh(welded, p);
  expect_same(pieces, certify_mesh(whole, p), what);
  return pieces;
}

/// The mesh as pieces chosen per triangle (piece_of[f]), welded on the given planes.
CutMesh pieces_by(const SurfaceMesh& m, const std::vector<std::size_t>& piece_of, std::vector<double> weld_z) {
  CutMesh out;
  const std::size_t n = weld_z.size();
  for (std::size_t k = 0; k < n; ++k) {
    auto part = std::make_shared<SurfaceMesh>();
    std::vector<std::uint32_t> local(m.num_vertices(), UINT32_MAX);
    for (std::uint32_t f = 0; f < m.num_triangles(); ++f)
      if (piece_of[f] == k)
        for (std::uint32_t v : m.triangles()[f]) local[v] = 0;
    for (std::uint32_t v = 0; v < m.num_vertices(); ++v)
      if (local[v] == 0) local[v] = part->add_vertex(m.positions()[v]);
    for (std::uint32_t f = 0; f < m.num_triangles(); ++f)
      if (piece_of[f] == k) {
        const auto& t = m.triangles()[f];
        part->add_triangle(local[t[0]], local[t[1]], local[t[2]]);
      }
    out.parts.push_back(part);
  }
  out.pieces.count = n;
  out.pieces.weld_z = std::move(weld_z);
  auto parts = out.parts;
  out.pieces.read = [parts](std::size_t k) { return parts.at(k); };
  return out;
}

SurfaceMesh tube() {
  SurfaceMesh m;
  add_tube(m, 0, 0, 1, 0, 6, 12);
  return m;
}

TEST(MeshPieces, AClosedTubeCutAtItsLevelsIsWeldedBackAndCertified) {
  const SurfaceMesh m = tube();
  for (const std::vector<double>& planes : std::vector<std::vector<double>>{{}, {3}, {1, 2, 4}, {0, 6}, {1, 2, 3, 4, 5}}) {
    const CutMesh c = cut(m, planes);
    const MeshCertificate cert = check_pieces(c, "planes " + std::to_string(planes.size()));
    EXPECT_TRUE(cert.ok()) << (cert.problems.empty() ? "" : cert.problems[0]);
    EXPECT_EQ(cert.vertices, m.num_vertices());
    EXPECT_EQ(cert.genus, 0);
    Progress p;
    EXPECT_EQ(cert.volume, certify_mesh(weld_pieces(WeldedPieces(c.pieces)), p).volume);
  }
}

TEST(MeshPieces, DefectsOnAndAcrossThePlanesAreFoundAsInTheWeldedSurface) {
  const std::vector<double> planes{2, 4};
  {  // a hole at the plane, in the upper piece
    SurfaceMesh m = tube();
    std::vector<SurfaceMesh::Triangle> t(m.triangles().begin(), m.triangles().end());
    t.erase(t.begin() + 12 + 2 * 12 * 2);  // first side triangle of level 2
    SurfaceMesh h;
    for (auto q : m.positions()) h.add_vertex(q);
    for (auto q : t) h.add_triangle(q[0], q[1], q[2]);
    EXPECT_EQ(check_pieces(cut(h, planes), "hole").boundary_edges, 3u);
  }
  {  // a flipped triangle touching the plane
    SurfaceMesh m;
    add_tube(m, 0, 0, 1, 0, 6, 12);
    SurfaceMesh f;
    for (auto q : m.positions()) f.add_vertex(q);
    for (std::size_t i = 0; i < m.num_triangles(); ++i) {
      const auto q = m.triangles()[i];
      i == 12 + 2 * 12 * 2 + 1 ? f.add_triangle(q[0], q[2], q[1]) : f.add_triangle(q[0], q[1], q[2]);
    }
    EXPECT_GT(check_pieces(cut(f, planes), "flipped").inconsistent_edges, 0u);
  }
  {  // a fin on an edge of the plane, pointing into the upper piece: non-manifold edge across pieces
    SurfaceMesh m = tube();
    const std::uint32_t apex = m.add_vertex({0.2, 0.1, 3});
    m.add_triangle(2 * 12 + 0, 2 * 12 + 1, apex);
    EXPECT_GT(check_pieces(cut(m, planes), "fin").non_manifold_edges, 0u);
  }
  {  // two tubes meeting at one cap centre on the plane: a bow-tie vertex across pieces
    SurfaceMesh m;
    add_tube(m, 0, 0, 1, 0, 2, 8);
    add_tube(m, 0, 0, 1, 2, 2, 8);
    for (std::uint32_t v = 26; v < 26 + 8; ++v) m.positions()[v].z += 0.5;  // its bottom cap above the plane
    m.positions()[3 * 8 + 1] = {5, 5, 2};  // the first tube's top centre, unused below: isolated on the plane
    // weld the two cap centres at z = 2 into one vertex (the second tube's bottom centre)
    SurfaceMesh w;
    for (auto q : m.positions()) w.add_vertex(q);
    const std::uint32_t top_a = 3 * 8 + 1, bottom_b = 3 * 8 + 2 + 3 * 8;
    for (auto q : m.triangles()) {
      for (auto& v : q)
        if (v == top_a) v = bottom_b;
      w.add_triangle(q[0], q[1], q[2]);
    }
    const MeshCertificate c = check_pieces(cut(w, planes), "bow-tie");
    EXPECT_GT(c.non_manifold_vertices, 0u);
    EXPECT_EQ(c.isolated_vertices, 1u);  // the first tube's own top centre, now unused
  }
  {  // a cavity across both planes: inward it is right, outward wrong
    for (bool inward : {true, false}) {
      SurfaceMesh m = tube();
      add_tube(m, 0, 0, 0.5, 1, 4, 10, inward);
      const MeshCertificate c = check_pieces(cut(m, planes), inward ? "cavity" : "outward cavity");
      EXPECT_EQ(c.components, 2u);
      EXPECT_EQ(c.oriented_outward, inward);
    }
  }
  {  // two crossing tubes: intersections within and between the pieces, more than are listed
    SurfaceMesh m;
    add_tube(m, 0, 0, 1, 0, 6, 40);
    add_tube(m, 0.7, 0, 1, 0, 6, 40);
    const MeshCertificate c = check_pieces(cut(m, {1.5, 3, 4.5}), "crossing");
    EXPECT_GT(c.self_intersecting_pairs, MeshCertificate::kMaxListedPairs);
  }
  {  // a vertex of the plane duplicated in the upper piece: the weld makes it one again
    SurfaceMesh m = tube();
    const std::uint32_t v = 2 * 12 + 5;
    const std::uint32_t copy = m.add_vertex(m.positions()[v]);
    SurfaceMesh d;
    for (auto q : m.positions()) d.add_vertex(q);
    int replaced = 0;
    for (auto q : m.triangles()) {
      const double zc = (m.positions()[q[0]].z + m.positions()[q[1]].z + m.positions()[q[2]].z) / 3;
      for (auto& x : q)
        if (x == v && zc > 2 && replaced++ % 2 == 0) x = copy;
      d.add_triangle(q[0], q[1], q[2]);
    }
    Progress p;
    EXPECT_FALSE(certify_mesh(d, p).ok());  // the mesh itself has a split fan
    const MeshCertificate c = check_pieces(cut(d, planes), "duplicate on the plane");
    EXPECT_TRUE(c.ok()) << (c.problems.empty() ? "" : c.problems[0]);
  }
  {  // pieces not joined: each open at the plane
    EXPECT_GT(check_pieces(cut(tube(), planes, 1), "unjoined").boundary_edges, 0u);
  }
  {  // a degenerate triangle and an isolated vertex on the plane, an empty piece
    SurfaceMesh m = tube();
    const std::uint32_t a = m.add_vertex({5, 5, 2}), b = m.add_vertex({6, 5, 2});
    const std::uint32_t c = m.add_vertex({7, 5, 2.5});
    m.add_triangle(a, b, m.add_vertex({7, 5, 2}));  // collinear, in the plane
    (void)c;
    const MeshCertificate cert = check_pieces(cut(m, {2, 2.2, 4}), "degenerate, isolated, empty piece");
    EXPECT_EQ(cert.degenerate_triangles, 1u);
  }
  {  // a piece flat in the plane between two others (two sections at one z): the ring's edges are
     // in the pieces below and above it but not in it, and pass through it
    SurfaceMesh m = tube();
    const std::size_t tube_triangles = m.num_triangles();
    for (int i = 0; i < 12; ++i) {  // a flat spike at each ring vertex of level 2, in the plane
      const Vec3 q = m.positions()[2 * 12 + i];
      const std::uint32_t a = m.add_vertex({0.5 * q.x, 0.5 * q.y, 2}), b = m.add_vertex({0.45 * q.x, 0.55 * q.y, 2});
      m.add_triangle(2 * 12 + i, a, b);
    }
    std::vector<std::size_t> piece_of(m.num_triangles());
    for (std::uint32_t f = 0; f < m.num_triangles(); ++f) {
      const auto& t = m.triangles()[f];
      const double z = (m.positions()[t[0]].z + m.positions()[t[1]].z + m.positions()[t[2]].z) / 3;
      piece_of[f] = f >= tube_triangles ? 1 : z < 2 ? 0 : 2;
    }
    const MeshCertificate c = check_pieces(pieces_by(m, piece_of, {std::nan(""), 2.0, 2.0}), "flat middle piece");
    EXPECT_EQ(c.components, 1u + 12);      // the spikes meet the tube at a vertex only
    EXPECT_EQ(c.boundary_edges, 3u * 12);  // the spikes' own edges only: the ring's are whole
  }
  {  // a sphere cut anywhere: its vertices are not on the planes, so the welded surface is open
    const SurfaceMesh s = test::icosphere(3, 1.0);
    const MeshCertificate c = check_pieces(cut(s, {-0.31, 0.2, 0.55}), "sphere cut off its vertices");
    EXPECT_FALSE(c.closed);
    EXPECT_TRUE(check_pieces(cut(s, {}), "sphere whole").ok());
  }
}

TEST(MeshPieces, TiledObjectsCutAtSectionPlanesHaveTheWholeCertificateQualityAndSlices) {
  PhantomOptions o;
  o.seed = 5;
  o.sections = 14;
  o.axons = 3;
  o.dendrite_spines = 2;
  o.field_size = 2.0;
  o.points_per_micron = 40;
  const Series series = generate_phantom(o);
  std::set<std::string> names;
  for (const Section& sec : series.sections)
    for (const Contour& c : sec.contours) names.insert(c.name);
  ASSERT_GE(names.size(), 3u);
  const std::vector<double> planes{series.sections[4].z, series.sections[5].z, series.sections[9].z};
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    Progress p;
    const SectionOutlines outlines = clean_outlines(series, name);
    const TiledObject t = tile_object(series, name, outlines, TilerOptions{}, p);
    ASSERT_FALSE(t.failed) << t.failure;
    const CutMesh c = cut(t.mesh, planes);
    const WeldedPieces welded(c.pieces);
    const SurfaceMesh whole = weld_pieces(welded);
    // Cut at section planes, the pieces weld back into the tiled surface.
    EXPECT_EQ(whole.num_vertices(), t.mesh.num_vertices());
    EXPECT_EQ(whole.num_triangles(), t.mesh.num_triangles());
    const MeshCertificate cert = check_pieces(c, name);
    EXPECT_TRUE(cert.ok()) << (cert.problems.empty() ? "" : cert.problems[0]);
    const MeshQuality qa = measure_quality(welded), qb = measure_quality(whole);
    EXPECT_EQ(qa.triangles, qb.triangles);
    EXPECT_EQ(qa.degenerate, qb.degenerate);
    EXPECT_EQ(qa.min_angle_deg, qb.min_angle_deg);
    EXPECT_EQ(qa.mean_min_angle_deg, qb.mean_min_angle_deg);
    EXPECT_EQ(qa.q_mean, qb.q_mean);
    EXPECT_EQ(qa.ratio_mean, qb.ratio_mean);
    EXPECT_EQ(qa.ratio_median, qb.ratio_median);
    EXPECT_EQ(qa.fraction_ratio_at_most, qb.fraction_ratio_at_most);
    const ContourReproduction ra = check_contour_reproduction(welded, series, outlines, {}, p);
    const ContourReproduction rb = check_contour_reproduction(whole, series, outlines, {}, p);
    EXPECT_TRUE(ra.ok()) << (ra.problems.empty() ? "" : ra.problems[0]);
    EXPECT_EQ(ra.sections_checked, rb.sections_checked);
    EXPECT_EQ(ra.max_deviation, rb.max_deviation);
    EXPECT_EQ(ra.worst_section, rb.worst_section);
    EXPECT_EQ(ra.in_plane_triangles, rb.in_plane_triangles);
    EXPECT_EQ(ra.problems, rb.problems);
    // A piece left out: the sections it held are reported as the welded surface's are.
    CutMesh holed = cut(t.mesh, planes);
    holed.pieces.read = [parts = holed.parts](std::size_t k) {
      return k == 1 ? std::make_shared<const SurfaceMesh>() : parts.at(k);
    };
    const WeldedPieces wh(holed.pieces);
    const ContourReproduction rc = check_contour_reproduction(wh, series, outlines, {}, p);
    const ContourReproduction rd = check_contour_reproduction(weld_pieces(wh), series, outlines, {}, p);
    EXPECT_EQ(rc.problems, rd.problems);
    EXPECT_EQ(rc.max_deviation, rd.max_deviation);
  }
}

TEST(MeshQuality, MedianFoundInItsBinIsTheSortedMedian) {
  // Many triangles of nearly equal ratio (one bin) and a spread: the median is the sorted one.
  SurfaceMesh m;
  std::vector<double> ratios;
  for (int i = 0; i < 301; ++i) {
    const double h = i < 200 ? 0.8660254 + 1e-9 * i : 0.1 + 0.003 * i;
    const std::uint32_t a = m.add_vertex({0, 0, double(i)}), b = m.add_vertex({1, 0, double(i)}),
                        c = m.add_vertex({0.5, h, double(i)});
    m.add_triangle(a, b, c);
  }
  const MeshQuality q = measure_quality(m);
  // Each triangle's ratio on its own mesh, sorted.
  for (const auto& t : m.triangles()) {
    SurfaceMesh one;
    for (std::uint32_t v : t) one.add_vertex(m.positions()[v]);
    one.add_triangle(0, 1, 2);
    ratios.push_back(measure_quality(one).ratio_median);
  }
  std::sort(ratios.begin(), ratios.end());
  EXPECT_EQ(q.ratio_median, ratios[ratios.size() / 2]);
  EXPECT_EQ(q.triangles, 301u);
}

// Written piece by piece, each per-object format has the bytes of the welded mesh written whole,
// also where the upper piece's duplicated plane vertex is renumbered compactly.
TEST(MeshPieces, WrittenPieceByPieceAreTheWholeMeshesBytes) {
  namespace fs = std::filesystem;
  const fs::path dir = um::test::temp_dir("pieces_write");
  SurfaceMesh m = tube();
  const std::uint32_t v = 2 * 12 + 5, copy = m.add_vertex(m.positions()[v]);
  SurfaceMesh d;
  for (auto q : m.positions()) d.add_vertex(q);
  for (auto q : m.triangles()) {
    const double zc = (m.positions()[q[0]].z + m.positions()[q[1]].z + m.positions()[q[2]].z) / 3;
    for (auto& x : q)
      if (x == v && zc > 2) x = copy;
    d.add_triangle(q[0], q[1], q[2]);
  }
  for (const CutMesh& c : {cut(tube(), {2, 4}), cut(d, {2, 4}), cut(tube(), {2, 4}, 1)}) {
    const WeldedPieces welded(c.pieces);
    const SurfaceMesh whole = weld_pieces(welded);
    for (const std::string format : {"obj", "off", "ply", "stl"}) {
      SCOPED_TRACE(format);
      const fs::path streamed = dir / ("streamed." + format);
      write_mesh_pieces("tube 1", welded, streamed, format);
      const fs::path at_once = ops::write_one_mesh({"tube 1", whole}, dir, "whole", format);
      EXPECT_EQ(io::read_file(streamed), io::read_file(at_once));
      EXPECT_FALSE(fs::exists(dir / ("streamed." + format + ".faces.partial")));
    }
  }
  EXPECT_THROW(write_mesh_pieces("x", WeldedPieces(cut(tube(), {}).pieces), dir / "x.mdl", "mdl"), InvalidInput);
}

}  // namespace
}  // namespace um
