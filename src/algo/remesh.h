#pragma once
// Surface remeshing to a given vertex count (issue 8, dissertation chapter 3) and the quality
// table of Table 3.1 for any input/output pair.
//
// Methods:
//   uniform     CVT with ρ = 1 (algo/cvt.h)
//   lfs         CVT with ρ = 1 / lfs² (lfs from the Voronoi poles, algo/curvature.h)
//   curvature   CVT with ρ = √κ over the whole surface, without the segmentation of §3.4
//               (κ from jet fitting; floored at 5 % of its area-weighted mean so flat parts
//               keep some seeds)
//   kcvt        κCVT (§3.4-3.5): the curvature-dominant segmentation (algo/segmentation.h),
//               the seeds shared out by ∫√κ per region, CVT with ρ = √κ (κ of the whole
//               surface) with every cell kept inside its region, and the regions joined by the
//               stitches and connectors of the segmented RVD (algo/cvt.h)
//   isotropic   CGAL's isotropic remeshing with the edge length that gives about `samples`
//               vertices (the alternative a user would pick)
#include <string>
#include <vector>

#include "algo/cvt.h"
#include "algo/verify.h"
#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um {

enum class RemeshMethod { uniform, lfs, curvature, kcvt, isotropic };

/// "uniform", "lfs", "curvature", "kcvt", "isotropic"; throws InvalidInput for anything else.
RemeshMethod parse_remesh_method(const std::string& name);
const char* remesh_method_name(RemeshMethod m);

struct RemeshOptions {
  RemeshMethod method = RemeshMethod::uniform;
  std::size_t samples = 1000;       ///< vertices wanted
  std::uint64_t seed = 1;
  int lloyd_iterations = 5;
  int lbfgs_iterations = 30;
  int isotropic_iterations = 5;
  int topology_rounds = 0;          ///< CVT methods: seeds added where cells are not disks (algo/cvt.h)
  double alpha = 1.1;               ///< kcvt: r_p = 2 α lfs(p)
  /// kcvt: r_A at most this many seed spacings of a uniform sampling (see algo/segmentation.h).
  double radius_cap_spacings = 2;
  /// kcvt: a region whose share of ∫ρ would give it fewer seeds joins its longest neighbour.
  double min_region_seeds = 3;
  /// When the output is closed and manifold but has self-intersections (an RDT's vertices on a
  /// curved surface can make a triangle cross a neighbour's), the triangles involved are cut
  /// out with a ring around them and the hole re-filled (algo/mesh_repair.h), and kept when
  /// the repaired mesh certifies.
  bool repair_self_intersections = true;
  std::size_t threads = 0;
};

/// Table 3.1's columns, plus the counts behind them.
struct RemeshQuality {
  std::size_t vertices = 0, triangles = 0;
  /// Faces with a non-manifold edge (not exactly two faces, or two faces that disagree on
  /// its direction) or a non-manifold vertex (its faces are not one fan): Table 3.1's errors.
  std::size_t errors = 0;
  std::size_t nonmanifold_edges = 0, nonmanifold_vertices = 0;
  /// One-way distance from the input to the output over the input's bounding-box diagonal:
  /// mean and root mean square over `distance_samples` points spread over the input by area.
  double h_mean = 0, h_rms = 0, h_max = 0;
  std::size_t distance_samples = 0;
  double q_min = 0, q_mean = 0;                 ///< eq. 3.7
  double min_angle_deg = 0, mean_min_angle_deg = 0;
};

/// Measures `output` against `input`. `samples` points (at least the input's vertices) are
/// drawn deterministically.
RemeshQuality measure_remesh(const SurfaceMesh& input, const SurfaceMesh& output, std::size_t samples = 50000,
                             std::uint64_t seed = 7);

struct RemeshResult {
  SurfaceMesh mesh;
  RemeshQuality quality;
  CvtResult cvt;                   ///< the CVT's figures (CVT methods only; its mesh moved to `mesh`)
  MeshCertificate certificate;     ///< of `mesh` (closed, manifold, outward, no self-intersection)
  std::size_t self_intersections_repaired = 0;  ///< pairs found before the repair that removed them
  std::vector<std::string> repair_actions;      ///< what that repair did, one line per step
  /// Seeds beyond `samples` so that every connected component has at least 4 (a closed
  /// triangulation's least); each component is then remeshed as a region of its own.
  std::size_t seeds_added_for_components = 0;
  /// CVT methods: connected components kept as they were (fewer than 4 seeds by their share
  /// of the area, or seeds for half their vertices or more); in the output after the rest.
  std::size_t components_kept = 0;
  double density_seconds = 0, remesh_seconds = 0, measure_seconds = 0;
  double edge_length = 0;          ///< isotropic: the target edge length used
  /// kcvt: the region of each output triangle (the one most of its corners come from; a stitch
  /// between two regions takes its first corner's).
  std::vector<std::uint32_t> output_region;
  /// kcvt: the segmentation of the input (a region per input triangle) and its figures.
  std::vector<std::uint32_t> triangle_region;
  std::size_t regions = 0, incompatible_pairs = 0;
  double segmentation_seconds = 0;
};

/// Remeshes a closed, manifold surface. Throws InvalidInput (not closed or not manifold:
/// repair first), Cancelled.
RemeshResult remesh(const SurfaceMesh& mesh, const RemeshOptions& options, Progress& progress);

/// The density a CVT method uses, per vertex of `mesh` (the isotropic method has none).
std::vector<double> remesh_density(const SurfaceMesh& mesh, RemeshMethod method, Progress& progress);

}  // namespace um
