#pragma once
// Simulation meshes (issue 7), shared by the CLI and the app: the extracellular space of a
// forest in a box (algo/ecs.h) with its regions, and tetrahedral meshes of the objects (and
// the ECS) made by Debian's `tetgen` program, run as a separate process (it is AGPL).
//
// Markers, written to report.json with their names:
//   boundary (face) markers: 1..6 the box faces x-, x+, y-, y+, z-, z+; 10 + 2n the surface of
//   object n (1-based; with an ECS it is the wall between the object and the space);
//   11 + 2n object n's cut face on the box;
//   region (tetrahedron) attributes: 1 the ECS, 1 + n object n.
#include <filesystem>
#include <string>
#include <vector>

#include "algo/ecs.h"
#include "algo/verify.h"
#include "core/progress.h"
#include "io/mesh_io.h"

namespace um::ops {

struct EcsRun {
  EcsResult result;
  std::vector<std::string> names;     ///< of the input objects
  MeshCertificate ecs_certificate;
  std::vector<MeshCertificate> clipped_certificates;  ///< per clipped object
  bool ok() const;                    ///< all certified and the volumes tile the box within 0.1 %
};

/// "X0,Y0,Z0,X1,Y1,Z1" (mesh units) into a box; throws InvalidInput saying what is wrong.
EcsBox parse_ecs_box(const std::string& text);
/// The box as parse_ecs_box reads it (shortest round-trip numbers).
std::string ecs_box_text(const EcsBox& box);
/// A box around all the objects, `margin` (a fraction of the bounding box's diagonal) larger on
/// every side: the default the app offers (the ECS then surrounds every object, none is cut).
EcsBox box_around(const std::vector<NamedMesh>& objects, double margin);

/// Builds the ECS and certifies it and the clipped objects.
EcsRun ecs_run(const std::vector<NamedMesh>& objects, const EcsBox& box, Progress& progress);

/// The ECS (named `ecs`) then the clipped objects, for write_mesh_file.
std::vector<NamedMesh> ecs_meshes(const EcsRun& run);
/// The ECS's regions: name of each region id.
std::string ecs_region_name(const EcsRun& run, int region);
std::string ecs_json(const EcsRun& run, const std::string& command);
std::string ecs_summary(const EcsRun& run);
/// Writes `path` (.obj: the ECS and the clipped objects), `<stem>.ecs.json` and
/// `<stem>.ecs_regions.ply` (the ECS with an int `region` per triangle).
void write_ecs(const EcsRun& run, const std::filesystem::path& path, const std::string& command);

struct TetOptions {
  double max_volume = -1;     ///< tetgen -a: largest tetrahedron volume (mesh units^3); < 0 none
  double radius_edge = 2.0;   ///< tetgen -q: largest radius-edge ratio; <= 0: no quality bound (no -q)
  std::string tetgen = "tetgen";  ///< the program
};

struct TetRegion {
  std::string name;
  int attribute = 0;
  std::vector<Vec3> seeds;     ///< a point strictly inside each of its pieces, given to tetgen
  std::size_t tetrahedra = 0;
  double volume = 0;           ///< of its tetrahedra
  double surface_volume = 0;   ///< enclosed by its surface mesh
};

struct TetMesh {
  std::vector<Vec3> nodes;
  std::vector<std::array<std::uint32_t, 4>> tets;   ///< 0-based
  std::vector<int> tet_region;                      ///< attribute per tetrahedron
  std::vector<std::array<std::uint32_t, 3>> faces;  ///< boundary faces, 0-based
  std::vector<int> face_marker;
  std::vector<TetRegion> regions;
  std::vector<std::pair<int, std::string>> markers;  ///< boundary marker -> name
  double seconds = 0;
  std::string tetgen_command;
  /// Enclosed volumes no seed reached, given to the region whose surface holds them.
  std::size_t unseeded_volumes = 0;
};

/// Checks the input as tetgen needs it (each surface certified; objects disjoint) and throws
/// InvalidInput explaining what tetgen would reject and what to do; writes OUTDIR/mesh.smesh,
/// runs tetgen there (Cancel kills it), reads mesh.1.* back and renames them mesh.node,
/// mesh.ele, mesh.face; writes mesh.vtu and report.json. With `ecs`, the space and the
/// clipped objects are meshed together; else the objects alone.
TetMesh tetrahedralize(const std::vector<NamedMesh>& objects, const EcsRun* ecs, const TetOptions& options,
                       const std::filesystem::path& outdir, const std::string& command, Progress& progress);

std::string tetmesh_summary(const TetMesh& mesh);

}  // namespace um::ops
