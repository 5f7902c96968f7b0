#pragma once
// Aligned cells (algo/aligned_cells.h) for `ultramesh-cli aligned-cells`, the app and the
// benchmark: the cells of meshes from their GVD, the files, the report, and TetGen's
// tetrahedra for the same box beside them (Debian's `tetgen` as a separate process, through
// ops/simulation_mesh.h: the extracellular space of the box and the objects, meshed together).
//
// Files (the extension picks the format):
//  * .vtu: VTK XML unstructured grid of polyhedra (cell type 42, arrays inline base64 binary),
//    each cell with its own points; cell data `object` (index of its generalized Voronoi cell), `site`, `volume`,
//    `sphericity`, `boundary_pieces`, `other_objects`; field data `object_names`.
//  * .obj: per cell its vertices and an `o cell_<index>_<object>` group of polygons
//    (counter-clockwise seen from outside).
#include <filesystem>
#include <string>
#include <vector>

#include "algo/aligned_cells.h"
#include "algo/gvd.h"
#include "core/progress.h"
#include "io/mesh_io.h"
#include "ops/simulation_mesh.h"

namespace um::ops {

/// The aligned cells of `meshes` from `gvd` (computed from the same meshes in the same order).
AlignedCells aligned_cells_of(const std::vector<NamedMesh>& meshes, const GvdDiagram& gvd,
                              const AlignedCellOptions& options, Progress& progress);

/// Writes .vtu or .obj (by the extension); throws IoError / InvalidInput.
void write_aligned_cells(const AlignedCells& cells, const std::filesystem::path& path);

/// TetGen's tetrahedralisation of the same box: the ECS of `meshes` in `box` and the objects.
struct TetgenComparison {
  double radius_edge = 0;      ///< -q bound (0: none)
  bool ran = false;
  std::string error;           ///< why it did not run or failed
  std::size_t tetrahedra = 0, nodes = 0;
  double seconds = 0;          ///< tetgen's own run, without the ECS
  std::string command;
};
TetgenComparison tetgen_for_box(const std::vector<NamedMesh>& meshes, const Box3& box, const TetOptions& options,
                                const std::filesystem::path& outdir, Progress& progress);

/// The report: options, the GVD's size, the cells' statistics (counts, properties, quality,
/// volumes, times), cells per object, and the TetGen runs beside them.
std::string aligned_cells_json(const AlignedCells& cells, const GvdDiagram& gvd, const AlignedCellOptions& options,
                               const std::vector<TetgenComparison>& tetgen, const std::string& command,
                               const std::string& source, double wall_seconds);

/// A few lines for the console and the app's log.
std::string aligned_cells_summary(const AlignedCells& cells, const std::vector<TetgenComparison>& tetgen);

}  // namespace um::ops
