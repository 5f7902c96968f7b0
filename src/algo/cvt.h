#pragma once
// Centroidal Voronoi tessellation on a triangle surface (issue 8, dissertation §3.3): the
// restricted Voronoi diagram (RVD) of seeds on the surface, computed exactly per triangle as in
// Yan et al. 2009 (each triangle clipped by the bisector planes of the seeds whose cells meet
// it), the CVT energy of eq. 3.4 with a density linear over each triangle, its gradient, its
// minimisation by Lloyd iterations then L-BFGS (liblbfgs, Liu et al. 2009), and the restricted
// Delaunay triangulation (RDT, the dual of the RVD) as the output surface.
//
// Topology: the RDT is homeomorphic to the surface when every restricted Voronoi cell is a
// topological disk (the topological ball property, Theorem 6). The RVD reports the cells that
// are not (several pieces, or a piece with a hole), and the output's faces with non-manifold
// edges or vertices are counted by the caller (algo/remesh.h).
//
// Units: positions in mesh units; the density is relative (any positive scale). Determinism:
// for a given mesh, density, options and seed the result is the same on any number of threads
// (sums are made per fixed chunk of triangles and added in chunk order).
#include <array>
#include <cstdint>
#include <vector>

#include "core/progress.h"
#include "model/surface_mesh.h"

namespace um {

struct CvtOptions {
  std::size_t samples = 1000;        ///< seeds: vertices of the output
  int lloyd_iterations = 5;          ///< first, to get close
  int lbfgs_iterations = 30;         ///< then L-BFGS (0: Lloyd only)
  int lbfgs_memory = 7;              ///< Hessian updates kept (m of Liu et al.)
  std::uint64_t seed = 1;            ///< of the initial sampling
  bool project_seeds = true;         ///< output vertices moved onto the input surface
  std::size_t threads = 0;           ///< 0: one per core
  /// Topology mode (Yan et al.): up to this many rounds of a seed added in every cell that
  /// is not a disk or is at a non-manifold edge or vertex of the output, then half the
  /// iterations again (0: off).
  int topology_rounds = 0;
};

/// Sums over the restricted Voronoi cells.
struct RvdSums {
  std::vector<double> mass;    ///< ∫_{R_i} ρ dσ per seed
  std::vector<Vec3> moment;    ///< ∫_{R_i} ρ x dσ per seed
  double energy = 0;           ///< eq. 3.4: Σ_i ∫_{R_i} ρ |x - z_i|² dσ
  /// dF/dz_i = 2 (mass_i z_i - moment_i).
  Vec3 gradient(std::size_t i, const Vec3& z) const {
    return 2.0 * (mass[i] * z - moment[i]);
  }
};

/// The combinatorics of the RVD: its dual triangles and the cells that break the topological
/// ball property.
struct RvdTopology {
  /// One triangle per RVD vertex where three cells meet inside a triangle of the surface,
  /// oriented like the surface; a triple met more than once is kept once (the way most copies
  /// turn) and counted, or dropped when its copies turn both ways equally (cancelled).
  std::vector<std::array<std::uint32_t, 3>> triangles;
  std::size_t repeated_triangles = 0;
  std::vector<std::uint32_t> cells_not_disks;   ///< seeds whose cell has several pieces or a hole
  std::size_t empty_cells = 0;                  ///< seeds whose cell misses the surface
  std::vector<std::uint32_t> cells_at_errors;   ///< seeds at the output's non-manifold edges and vertices
  /// With regions (see centroidal_voronoi_remesh): the stitches, one per change of cell along
  /// a mesh edge between two regions, and the connectors, the triangles of the polygon of
  /// cells around each mesh vertex where three or more regions meet (`junctions`).
  std::size_t stitch_triangles = 0, junction_triangles = 0, junctions = 0;
  std::size_t uncovered_triangles = 0;          ///< in regions without seeds
  std::size_t degenerate_triangles = 0;         ///< dual triangles naming a cell twice (left out)
  /// Per mesh vertex, the cell holding it (the last found when regions meet there).
  std::vector<std::uint32_t> vertex_cell;
  /// Triples found as often one way round as the other (a fold): all left out.
  std::size_t cancelled_triangles = 0;
};

/// The RVD of `seeds` on `mesh` (closed, manifold, certified) with `density` per mesh vertex
/// (> 0, interpolated linearly over each triangle). With `topology`, also its combinatorics.
/// Throws InvalidInput when the mesh has a boundary or non-manifold edge.
RvdSums restricted_voronoi(const SurfaceMesh& mesh, const std::vector<double>& density, const std::vector<Vec3>& seeds,
                           RvdTopology* topology, std::size_t threads = 0);

/// The RVD of a surface divided into regions (a region per triangle): each seed belongs to a
/// region (`seed_region`) and its cell is restricted to that region. The topology then also
/// holds the stitches and connectors that join the regions' triangulations into one surface.
RvdSums segmented_restricted_voronoi(const SurfaceMesh& mesh, const std::vector<double>& density,
                                     const std::vector<std::uint32_t>& triangle_region, const std::vector<Vec3>& seeds,
                                     const std::vector<std::uint32_t>& seed_region, RvdTopology* topology,
                                     std::size_t threads = 0);

/// `n` points on the triangles of one region (region per triangle), by density times area.
std::vector<Vec3> sample_region(const SurfaceMesh& mesh, const std::vector<double>& density,
                                const std::vector<std::uint32_t>& triangle_region, std::uint32_t region, std::size_t n,
                                std::uint64_t seed);

/// `n` points on the surface drawn with probability proportional to the density times the
/// area (deterministic for `seed`).
std::vector<Vec3> sample_surface(const SurfaceMesh& mesh, const std::vector<double>& density, std::size_t n,
                                 std::uint64_t seed);

struct CvtResult {
  SurfaceMesh mesh;                ///< the RDT over the seeds that have a cell
  std::vector<Vec3> seeds;         ///< optimised (before projection)
  double energy_initial = 0, energy_final = 0;
  int lloyd_done = 0, lbfgs_done = 0, evaluations = 0;
  std::size_t seeds_added = 0;     ///< by the topology mode
  int topology_rounds_done = 0;
  RvdTopology topology;            ///< of the final RVD (its triangles are `mesh`'s, renumbered)
  std::vector<std::uint32_t> seed_region;  ///< with regions: the region of each seed
  std::vector<std::uint32_t> vertex_region;  ///< with regions: the region of each output vertex
};

/// The surface divided into regions and the seeds each gets (for κCVT, algo/remesh.h).
struct CvtRegions {
  std::vector<std::uint32_t> triangle_region;   ///< region per triangle, 0 .. count-1
  std::vector<std::size_t> seeds;               ///< per region, >= 1
};

/// Samples, optimises and triangulates. Throws InvalidInput (mesh not closed and manifold,
/// density not positive, fewer than 4 samples), Cancelled.
/// With `regions`, each region gets its seeds and their cells stay inside it (the energy is the
/// sum of the regions', optimised together), and the output joins the regions by the stitches
/// and connectors of the segmented RVD; options.samples is then ignored.
CvtResult centroidal_voronoi_remesh(const SurfaceMesh& mesh, const std::vector<double>& density, const CvtOptions& options,
                                    Progress& progress, const CvtRegions* regions = nullptr);

}  // namespace um
