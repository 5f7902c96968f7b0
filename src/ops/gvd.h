#pragma once
// The GVD operations shared by `ultramesh-cli gvd|path|explode` and the app: the diagram of
// meshes or of one section's contours (algo/gvd.h), its files, report.json, shortest paths on
// it and exploded views.
//
// Files (the extension picks the format):
//  * .obj: the GVD's points once, then per object an `o NAME` group with the facets bounding its
//    cell, oriented into the cell (3-D `f`, 2-D `l` segments with the cell on their left). A
//    facet between two cells is in both groups, once each way.
//  * .ply: every facet once, faces (3-D) or edges (2-D) with `int inner` and `int outer`, the
//    object indices of the two cells (the face's normal, or the edge's left, towards inner).
//  * .vtk: legacy VTK polydata, polygons (3-D) or lines (2-D), cell data `inner` and `outer`.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "algo/gvd.h"
#include "core/progress.h"
#include "io/mesh_io.h"
#include "model/series.h"

namespace um::ops {

/// The meshes as the GVD's objects (copies), in the same order.
std::vector<GvdMeshObject> gvd_objects_of(const std::vector<NamedMesh>& meshes);

/// The GVD of 3-D meshes, one object each.
GvdDiagram gvd_of_meshes(const std::vector<NamedMesh>& meshes, const GvdOptions& options, Progress& progress);

/// The GVD of one section's closed contours in section coordinates, one object per name
/// (several contours of a name are one object). Throws InvalidInput naming the section when the
/// series has no such section or it has fewer than two objects.
GvdDiagram gvd_of_section(const Series& series, int section, const GvdOptions& options, Progress& progress);

/// Writes the diagram as .obj, .ply or .vtk (by the extension); throws IoError / InvalidInput.
void write_gvd(const GvdDiagram& gvd, const std::filesystem::path& path);

/// report.json: the options, octree depth, leaves, vertices, memory (and a uniform grid's cell
/// count at the finest leaf size), refinement rounds, what is unresolved, unseparated or
/// ambiguous, whether every object is separated, per object its neighbours with the shared
/// area (2-D: length), times per stage and the wall time.
std::string gvd_report_json(const GvdDiagram& gvd, const GvdOptions& options, const std::string& command,
                            const std::string& source, double wall_seconds);

/// A GVD's boundary complex read back from a file `write_gvd` wrote as .obj (v, f and l lines;
/// any OBJ mesh works). Throws IoError / InvalidInput naming the file and line.
struct GvdComplex {
  std::vector<Vec3> points;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> edges;
};
GvdComplex read_gvd_complex(const std::filesystem::path& obj);

/// The meshes moved by GvdDiagram::explode around the object named `anchor` (InvalidInput
/// listing the names when there is none).
std::vector<NamedMesh> exploded_meshes(const std::vector<NamedMesh>& meshes, const GvdDiagram& gvd,
                                       const std::string& anchor, double lambda);

}  // namespace um::ops
