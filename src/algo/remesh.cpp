#include "algo/remesh.h"

#include <CGAL/Polygon_mesh_processing/remesh.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>

#include "algo/curvature.h"
#include "algo/detail/cgal_surface_mesh.h"
#include "algo/detail/triangle_adjacency.h"
#include "algo/detail/triangle_tree.h"
#include "algo/detail/union_find.h"
#include "algo/mesh_quality.h"
#include "algo/mesh_repair.h"
#include "algo/segmentation.h"
#include "core/errors.h"
#include "core/parallel.h"

namespace um {

namespace PMP = CGAL::Polygon_mesh_processing;
using detail::CgalPoint;
using detail::CgalSurfaceMesh;

RemeshMethod parse_remesh_method(const std::string& name) {
  if (name == "uniform") return RemeshMethod::uniform;
  if (name == "lfs") return RemeshMethod::lfs;
  if (name == "curvature") return RemeshMethod::curvature;
  if (name == "isotropic") return RemeshMethod::isotropic;
  if (name == "kcvt") return RemeshMethod::kcvt;
  throw InvalidInput("", 0, "unknown remeshing method '" + name + "'", "use uniform, lfs, curvature, kcvt or isotropic");
}

const char* remesh_method_name(RemeshMethod m) {
  switch (m) {
    case RemeshMethod::uniform: return "uniform";
    case RemeshMethod::lfs: return "lfs";
    case RemeshMethod::curvature: return "curvature";
    case RemeshMethod::kcvt: return "kcvt";
    case RemeshMethod::isotropic: return "isotropic";
  }
  return "?";
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Area of each vertex's share of its triangles (a third of each).
std::vector<double> vertex_areas(const SurfaceMesh& mesh) {
  std::vector<double> area(mesh.num_vertices(), 0);
  const auto& pos = mesh.positions();
  for (const auto& t : mesh.triangles()) {
    const double a = 0.5 * norm(cross(pos[t[1]] - pos[t[0]], pos[t[2]] - pos[t[0]])) / 3;
    for (int k = 0; k < 3; ++k) area[t[k]] += a;
  }
  return area;
}

/// The seed spacing of N seeds spread evenly over `area`: the side of the equilateral triangles
/// (area √3/4 L² each) of a closed surface with F ≈ 2N.
double uniform_spacing(double area, std::size_t n) {
  return std::sqrt(2 * area / (std::sqrt(3.0) * static_cast<double>(std::max<std::size_t>(n, 4))));
}

/// ∫ρ over each region (ρ linear over each triangle), and over the whole surface in `total`.
std::vector<double> region_weights(const SurfaceMesh& mesh, const std::vector<double>& rho,
                                   const std::vector<std::uint32_t>& triangle_region, std::size_t regions, double& total) {
  std::vector<double> weight(regions, 0);
  const auto& pos = mesh.positions();
  total = 0;
  for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
    const auto& c = mesh.triangles()[t];
    const double w = 0.5 * norm(cross(pos[c[1]] - pos[c[0]], pos[c[2]] - pos[c[0]])) * (rho[c[0]] + rho[c[1]] + rho[c[2]]) / 3;
    weight[triangle_region[t]] += w;
    total += w;
  }
  return weight;
}

/// N_i = N ∫_{M_i} ρ / ∫_S ρ (§3.4), rounded by largest remainder so they add up to N, at
/// least one per region.
std::vector<std::size_t> share_seeds(const SurfaceMesh& mesh, const std::vector<double>& rho,
                                     const std::vector<std::uint32_t>& triangle_region, std::size_t regions, std::size_t n) {
  double total = 0;
  const std::vector<double> weight = region_weights(mesh, rho, triangle_region, regions, total);
  std::vector<std::size_t> out(regions, 1);
  std::vector<std::pair<double, std::size_t>> remainder;
  std::size_t given = 0;
  for (std::size_t r = 0; r < regions; ++r) {
    const double exact = static_cast<double>(n) * weight[r] / total;
    out[r] = std::max<std::size_t>(1, static_cast<std::size_t>(exact));
    given += out[r];
    remainder.push_back({-(exact - std::floor(exact)), r});
  }
  std::sort(remainder.begin(), remainder.end());
  for (std::size_t k = 0; given < n && k < remainder.size(); ++k, ++given) ++out[remainder[k].second];
  return out;
}

/// A closed triangulation needs at least 4 vertices: a connected component of the surface
/// (`triangle_component`, 0 .. components-1) whose regions together get fewer seeds (a small
/// piece of a many-piece object, when seeds are shared by ∫ρ) has its largest region given the
/// rest. Returns the seeds added.
constexpr std::size_t kMinSeedsPerComponent = 4;

std::size_t ensure_component_seeds(const SurfaceMesh& mesh, const std::vector<std::uint32_t>& triangle_component,
                                   std::size_t components, const std::vector<std::uint32_t>& triangle_region,
                                   std::vector<std::size_t>& seeds) {
  std::vector<double> area(seeds.size(), 0);
  std::vector<std::uint32_t> region_component(seeds.size(), 0);
  const auto& pos = mesh.positions();
  for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
    const auto& c = mesh.triangles()[t];
    area[triangle_region[t]] += norm(cross(pos[c[1]] - pos[c[0]], pos[c[2]] - pos[c[0]]));
    region_component[triangle_region[t]] = triangle_component[t];  // a region lies in one component
  }
  std::vector<std::size_t> given(components, 0), largest(components, seeds.size());
  for (std::size_t r = 0; r < seeds.size(); ++r) {
    const std::uint32_t c = region_component[r];
    given[c] += seeds[r];
    if (largest[c] == seeds.size() || area[r] > area[largest[c]]) largest[c] = r;
  }
  std::size_t added = 0;
  for (std::size_t c = 0; c < components; ++c)
    if (largest[c] < seeds.size() && given[c] < kMinSeedsPerComponent) {
      seeds[largest[c]] += kMinSeedsPerComponent - given[c];
      added += kMinSeedsPerComponent - given[c];
    }
  return added;
}

/// The connected components of a closed surface as regions (numbered by first triangle).
std::vector<std::uint32_t> component_regions(const SurfaceMesh& mesh, std::size_t& count) {
  const auto nb = detail::triangle_neighbours(mesh);
  detail::UnionFind uf(nb.size());
  for (std::size_t t = 0; t < nb.size(); ++t)
    for (std::uint32_t u : nb[t]) uf.unite(t, u);
  std::vector<std::uint32_t> label(nb.size(), UINT32_MAX), out(nb.size());
  count = 0;
  for (std::size_t t = 0; t < nb.size(); ++t) {
    const std::size_t root = uf.find(t);
    if (label[root] == UINT32_MAX) label[root] = static_cast<std::uint32_t>(count++);
    out[t] = label[root];
  }
  return out;
}

/// Regions too small for `min_seeds` seeds of their own (by their share of ∫ρ) join the
/// neighbouring region they share the longest boundary with, smallest first, until none is
/// left: a cell that is a whole tiny region, or a region narrower than a cell, makes junctions
/// and stitches whose cells meet the boundary twice. Renumbers the regions; returns how many.
std::size_t absorb_small_regions(const SurfaceMesh& mesh, const std::vector<double>& rho,
                                 std::vector<std::uint32_t>& triangle_region, std::size_t regions, std::size_t n,
                                 double min_seeds) {
  const auto nb = detail::triangle_neighbours(mesh);
  const auto& pos = mesh.positions();
  const auto& tris = mesh.triangles();
  std::vector<char> alone;  // regions that are whole components: they keep their own seeds
  for (;;) {
    alone.resize(regions, 0);
    double total = 0;
    const std::vector<double> weight = region_weights(mesh, rho, triangle_region, regions, total);
    std::size_t smallest = regions;
    for (std::size_t r = 0; r < regions; ++r)
      if (!alone[r] && static_cast<double>(n) * weight[r] / total < min_seeds &&
          (smallest == regions || weight[r] < weight[smallest]))
        smallest = r;
    if (smallest == regions || regions == 1) break;
    std::map<std::uint32_t, double> border;
    for (std::size_t t = 0; t < tris.size(); ++t) {
      if (triangle_region[t] != smallest) continue;
      for (int k = 0; k < 3; ++k) {
        const std::uint32_t other = triangle_region[nb[t][k]];
        if (other != smallest) border[other] += norm(pos[tris[t][(k + 1) % 3]] - pos[tris[t][k]]);
      }
    }
    if (border.empty()) {
      alone[smallest] = 1;
      continue;
    }
    std::uint32_t into = border.begin()->first;
    for (const auto& [r, len] : border)
      if (len > border[into]) into = r;
    for (auto& r : triangle_region)
      if (r == smallest) r = into;
    // Renumber by first triangle.
    std::vector<std::uint32_t> label(regions, UINT32_MAX);
    std::uint32_t next = 0;
    std::vector<char> alone_next;
    for (auto& r : triangle_region) {
      if (label[r] == UINT32_MAX) {
        label[r] = next++;
        alone_next.push_back(alone[r]);
      }
      r = label[r];
    }
    regions = next;
    alone = std::move(alone_next);
  }
  return regions;
}

/// The region of each triangle of `after`, a repair of `before`: a triangle keeps the region
/// of the triangle of `before` with the same corners; a new one takes that of a triangle of
/// `before` at one of its corners, else of the triangle before it.
std::vector<std::uint32_t> regions_after_repair(const SurfaceMesh& before, const std::vector<std::uint32_t>& region,
                                                const SurfaceMesh& after) {
  if (region.size() != before.num_triangles()) return {};
  auto key = [](const Vec3& p) { return std::make_tuple(p.x, p.y, p.z); };
  std::map<std::tuple<double, double, double>, std::uint32_t> at_corner;
  std::map<std::array<std::tuple<double, double, double>, 3>, std::uint32_t> at_triangle;
  const auto& bp = before.positions();
  for (std::size_t t = 0; t < before.num_triangles(); ++t) {
    std::array<std::tuple<double, double, double>, 3> k;
    for (int c = 0; c < 3; ++c) {
      k[c] = key(bp[before.triangles()[t][c]]);
      at_corner.emplace(k[c], region[t]);
    }
    std::sort(k.begin(), k.end());
    at_triangle.emplace(k, region[t]);
  }
  std::vector<std::uint32_t> out;
  const auto& ap = after.positions();
  for (const auto& t : after.triangles()) {
    std::array<std::tuple<double, double, double>, 3> k;
    for (int c = 0; c < 3; ++c) k[c] = key(ap[t[c]]);
    std::sort(k.begin(), k.end());
    std::uint32_t r = out.empty() ? region.front() : out.back();
    if (const auto it = at_triangle.find(k); it != at_triangle.end()) r = it->second;
    else
      for (const auto& corner : k)
        if (const auto c = at_corner.find(corner); c != at_corner.end()) {
          r = c->second;
          break;
        }
    out.push_back(r);
  }
  return out;
}

}  // namespace

RemeshQuality measure_remesh(const SurfaceMesh& input, const SurfaceMesh& output, std::size_t samples, std::uint64_t seed) {
  RemeshQuality q;
  q.vertices = output.num_vertices();
  q.triangles = output.num_triangles();
  const detail::ManifoldErrors errors = detail::manifold_errors(output.triangles(), output.num_vertices());
  q.errors = errors.faces;
  q.nonmanifold_edges = errors.edges;
  q.nonmanifold_vertices = errors.vertices;
  const MeshQuality mq = measure_quality(output);
  q.q_min = mq.q_min;
  q.q_mean = mq.q_mean;
  q.min_angle_deg = mq.min_angle_deg;
  q.mean_min_angle_deg = mq.mean_min_angle_deg;
  if (output.num_triangles() == 0) {
    q.h_mean = q.h_rms = q.h_max = HUGE_VAL;
    return q;
  }
  Box3 box;
  for (const Vec3& p : input.positions()) box.extend(p);
  const double diagonal = norm(box.hi - box.lo);
  const detail::TriangleTree tree(output);
  const std::vector<double> ones(input.num_vertices(), 1.0);
  std::vector<Vec3> points = sample_surface(input, ones, std::max(samples, input.num_vertices()), seed);
  points.insert(points.end(), input.positions().begin(), input.positions().end());
  double sum = 0, sum2 = 0, worst = 0;
  for (const Vec3& p : points) {
    const double d = tree.distance(p);
    sum += d;
    sum2 += d * d;
    worst = std::max(worst, d);
  }
  q.distance_samples = points.size();
  q.h_mean = sum / points.size() / diagonal;
  q.h_rms = std::sqrt(sum2 / points.size()) / diagonal;
  q.h_max = worst / diagonal;
  return q;
}

std::vector<double> remesh_density(const SurfaceMesh& mesh, RemeshMethod method, Progress& progress) {
  std::vector<double> rho(mesh.num_vertices(), 1.0);
  if (method == RemeshMethod::lfs) {
    const std::vector<double> lfs = local_feature_size(mesh, progress);
    // A pole on the surface (a sliver's circumcentre) would give an infinite density: the
    // smallest lfs counted is a thousandth of the median.
    std::vector<double> sorted = lfs;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double floor = std::max(1e-300, 1e-3 * sorted[sorted.size() / 2]);
    for (std::size_t v = 0; v < rho.size(); ++v) {
      const double l = std::max(lfs[v], floor);
      rho[v] = 1 / (l * l);
    }
  } else if (method == RemeshMethod::curvature || method == RemeshMethod::kcvt) {
    const std::vector<VertexCurvature> k = vertex_curvatures(mesh, progress);
    const std::vector<double> area = vertex_areas(mesh);
    double weighted = 0, total = 0;
    for (std::size_t v = 0; v < rho.size(); ++v) {
      rho[v] = std::sqrt(k[v].kappa());
      weighted += rho[v] * area[v];
      total += area[v];
    }
    const double floor = total > 0 && weighted > 0 ? 0.05 * weighted / total : 1.0;
    for (double& r : rho) r = std::max(r, floor);
  }
  return rho;
}

RemeshResult remesh(const SurfaceMesh& mesh, const RemeshOptions& options, Progress& progress) {
  RemeshResult out;
  progress.set_total_weight(10);
  auto t0 = std::chrono::steady_clock::now();
  if (options.method == RemeshMethod::isotropic) {
    progress.begin_stage("isotropic remeshing", 8);
    double length = uniform_spacing(mesh.area(), options.samples);
    CgalSurfaceMesh result;
    for (int pass = 0; pass < 2; ++pass) {
      progress.throw_if_cancelled();
      CgalSurfaceMesh m;
      try {
        m = detail::to_cgal(mesh);
      } catch (const std::invalid_argument&) {
        throw InvalidInput("", 0, "the surface is not manifold", "repair it first (ultramesh-cli repair)");
      }
      PMP::isotropic_remeshing(faces(m), length, m, CGAL::parameters::number_of_iterations(options.isotropic_iterations));
      m.collect_garbage();
      result = std::move(m);
      out.edge_length = length;
      // One correction: the vertex count goes with 1 / L².
      const double ratio = static_cast<double>(result.number_of_vertices()) / static_cast<double>(options.samples);
      if (std::abs(ratio - 1) < 0.05) break;
      length *= std::sqrt(ratio);
      progress.advance(0.5);
    }
    out.mesh = detail::from_cgal(result);
    out.remesh_seconds = seconds_since(t0);
  } else {
    // Components too small for a remesh of their own (fewer than 4 seeds by their share of
    // the area, or seeds for half their vertices or more: the input is as coarse as asked)
    // are kept as they are; a CVT cannot make a closed surface of 1-3 cells, and a speck of
    // a dozen triangles would come out with holes.
    std::size_t components = 0;
    const std::vector<std::uint32_t> component = component_regions(mesh, components);
    std::vector<char> keep(components, 0);
    std::size_t samples = options.samples;
    if (components > 1) {
      const auto& pos = mesh.positions();
      std::vector<double> area(components, 0);
      std::vector<std::size_t> vertices(components, 0);
      std::vector<std::uint32_t> vertex_component(mesh.num_vertices(), UINT32_MAX);
      double total = 0;
      for (std::size_t t = 0; t < mesh.num_triangles(); ++t) {
        const auto& c = mesh.triangles()[t];
        const double a2 = norm(cross(pos[c[1]] - pos[c[0]], pos[c[2]] - pos[c[0]]));
        area[component[t]] += a2;
        total += a2;
        for (std::uint32_t v : c) vertex_component[v] = component[t];
      }
      for (std::uint32_t c : vertex_component)
        if (c != UINT32_MAX) ++vertices[c];
      for (std::size_t c = 0; c < components; ++c) {
        const double share = static_cast<double>(options.samples) * area[c] / std::max(total, 1e-300);
        keep[c] = share < static_cast<double>(kMinSeedsPerComponent) || 2 * share >= static_cast<double>(vertices[c]);
        if (keep[c]) {
          ++out.components_kept;
          samples -= std::min(samples, static_cast<std::size_t>(std::llround(share)));
        }
      }
    }
    // The part remeshed (`work`), and where each of its triangles comes from.
    SurfaceMesh rest, kept;
    std::vector<std::uint32_t> rest_from, kept_component;
    if (out.components_kept > 0) {
      std::vector<std::uint32_t> rest_index(mesh.num_vertices(), UINT32_MAX), kept_index(mesh.num_vertices(), UINT32_MAX);
      for (std::uint32_t t = 0; t < mesh.num_triangles(); ++t) {
        const bool k = keep[component[t]];
        SurfaceMesh& into = k ? kept : rest;
        auto& index = k ? kept_index : rest_index;
        std::array<std::uint32_t, 3> c{};
        for (int j = 0; j < 3; ++j) {
          const std::uint32_t v = mesh.triangles()[t][j];
          if (index[v] == UINT32_MAX) index[v] = into.add_vertex(mesh.positions()[v]);
          c[j] = index[v];
        }
        into.add_triangle(c[0], c[1], c[2]);
        (k ? kept_component : rest_from).push_back(k ? component[t] : t);
      }
      samples = std::max(samples, kMinSeedsPerComponent);
    }
    const SurfaceMesh& work = out.components_kept > 0 ? rest : mesh;
    // The components of `work`, numbered by first triangle (those of the input left remeshed).
    std::vector<std::uint32_t> work_component = component;
    std::size_t work_components = components;
    if (out.components_kept > 0) {
      std::vector<std::uint32_t> label(components, UINT32_MAX);
      work_components = 0;
      work_component.resize(rest_from.size());
      for (std::size_t t = 0; t < rest_from.size(); ++t) {
        std::uint32_t& l = label[component[rest_from[t]]];
        if (l == UINT32_MAX) l = static_cast<std::uint32_t>(work_components++);
        work_component[t] = l;
      }
    }
    if (work.num_triangles() > 0) {
      progress.begin_stage("density", 1);
      const std::vector<double> rho = remesh_density(work, options.method, progress);
      out.density_seconds = seconds_since(t0);
      Progress inner;
      inner.follow_cancellation_of(&progress);
      CvtRegions regions;
      if (options.method == RemeshMethod::kcvt) {
        t0 = std::chrono::steady_clock::now();
        progress.begin_stage("curvature-dominant segmentation", 2);
        const std::vector<double> lfs = local_feature_size(work, inner);
        SegmentationOptions so;
        so.alpha = options.alpha;
        so.threads = options.threads;
        so.radius_cap = options.radius_cap_spacings * uniform_spacing(work.area(), samples);
        Segmentation seg = curvature_dominant_segmentation(work, lfs, so, inner);
        seg.regions = absorb_small_regions(work, rho, seg.triangle_region, seg.regions, samples, options.min_region_seeds);
        out.regions = seg.regions;
        out.incompatible_pairs = seg.incompatible_pairs;
        regions.triangle_region = seg.triangle_region;
        regions.seeds = share_seeds(work, rho, seg.triangle_region, seg.regions, samples);
        out.seeds_added_for_components =
            ensure_component_seeds(work, work_component, work_components, regions.triangle_region, regions.seeds);
        out.triangle_region = std::move(seg.triangle_region);
        out.segmentation_seconds = seconds_since(t0);
      } else {
        // Each component a region of its own with at least 4 seeds: sampled over the whole
        // surface, a small component can get fewer (or none) and vanish from the output.
        if (work_components > 1) {
          regions.seeds = share_seeds(work, rho, work_component, work_components, samples);
          out.seeds_added_for_components =
              ensure_component_seeds(work, work_component, work_components, work_component, regions.seeds);
          regions.triangle_region = std::move(work_component);
        }
      }
      t0 = std::chrono::steady_clock::now();
      progress.begin_stage("centroidal Voronoi tessellation", 5);
      CvtOptions cvt;
      cvt.samples = samples;
      cvt.seed = options.seed;
      cvt.lloyd_iterations = options.lloyd_iterations;
      cvt.lbfgs_iterations = options.lbfgs_iterations;
      cvt.threads = options.threads;
      cvt.topology_rounds = options.topology_rounds;
      out.cvt = centroidal_voronoi_remesh(work, rho, cvt, inner, regions.triangle_region.empty() ? nullptr : &regions);
      out.mesh = std::move(out.cvt.mesh);
      out.cvt.mesh = SurfaceMesh();
      const auto& vr = out.cvt.vertex_region;
      if (options.method == RemeshMethod::kcvt && vr.size() == out.mesh.num_vertices())
        for (const auto& t : out.mesh.triangles())
          out.output_region.push_back(vr[t[1]] == vr[t[2]] ? vr[t[1]] : vr[t[0]]);
      else out.output_region.clear();
      out.remesh_seconds = seconds_since(t0);
    }
    if (out.components_kept > 0) {
      // The kept components join the output unchanged, each a region of its own (for κCVT's
      // colours), and the segmentation is stated per input triangle again.
      // (Regions only where the remeshed part has them for every triangle.)
      const bool by_region = options.method == RemeshMethod::kcvt && out.output_region.size() == out.mesh.num_triangles();
      std::map<std::uint32_t, std::uint32_t> kept_region;
      for (std::uint32_t c : kept_component) kept_region.emplace(c, 0);
      std::uint32_t next = static_cast<std::uint32_t>(out.regions);
      for (auto& [c, r] : kept_region) r = next++;
      const auto base = static_cast<std::uint32_t>(out.mesh.num_vertices());
      for (const Vec3& p : kept.positions()) out.mesh.add_vertex(p);
      for (std::size_t t = 0; t < kept.num_triangles(); ++t) {
        const auto& c = kept.triangles()[t];
        out.mesh.add_triangle(base + c[0], base + c[1], base + c[2]);
        if (by_region) out.output_region.push_back(kept_region[kept_component[t]]);
      }
      if (options.method == RemeshMethod::kcvt) {
        std::vector<std::uint32_t> per_input(mesh.num_triangles());
        for (std::size_t t = 0; t < rest_from.size(); ++t) per_input[rest_from[t]] = out.triangle_region[t];
        for (std::uint32_t t = 0; t < mesh.num_triangles(); ++t)
          if (keep[component[t]]) per_input[t] = kept_region[component[t]];
        out.triangle_region = std::move(per_input);
        out.regions = next;
      }
    }
  }
  progress.begin_stage("certificate", 0.5);
  {
    Progress inner;
    inner.follow_cancellation_of(&progress);
    out.certificate = certify_mesh(out.mesh, inner);
    const MeshCertificate& c = out.certificate;
    if (options.repair_self_intersections && !c.ok() && c.closed && c.manifold && !c.self_intersection_free) {
      RepairOptions ro;
      RepairReport report;
      SurfaceMesh repaired = repair_mesh(out.mesh, ro, report, inner);
      // Kept only when it certifies and is still the same surface topologically: the repair
      // may also fill, split or drop pieces, which a remesh must not do unnoticed.
      if (report.ok() && report.after.genus == c.genus && report.after.components == c.components) {
        out.self_intersections_repaired = c.self_intersecting_pairs;
        out.repair_actions = report.actions;
        out.output_region = regions_after_repair(out.mesh, out.output_region, repaired);
        out.mesh = std::move(repaired);
        out.certificate = report.after;
      }
    }
  }
  progress.begin_stage("measuring", 1);
  t0 = std::chrono::steady_clock::now();
  out.quality = measure_remesh(mesh, out.mesh);
  out.measure_seconds = seconds_since(t0);
  return out;
}

}  // namespace um
