#pragma once
// MCell 3 MDL geometry (../shared/docs/formats.md §4), written the way CellBlender lays a
// model out and read back as MCell's grammar does.
//
// Writing (write_mdl): into a folder,
//   Scene.geometry.mdl       one `NAME POLYGON_LIST` per object: VERTEX_LIST in microns,
//                            ELEMENT_CONNECTIONS 0-based triangles in the mesh's own order
//                            (counter-clockwise seen from outside, as SurfaceMesh keeps them),
//                            DEFINE_SURFACE_REGIONS with each region's ELEMENT_LIST;
//   Scene.instantiation.mdl  `INSTANTIATE Scene OBJECT { NAME OBJECT NAME {} ... }`;
//   Scene.main.mdl           ITERATIONS, TIME_STEP and the two INCLUDE_FILEs: a model MCell
//                            runs as is, to which the user adds molecules and release sites.
// Object and region names become MDL identifiers (a letter, then letters, digits and '_'; not
// an MDL keyword; unique); each rename is reported. Numbers are the shortest decimals that
// read back to the same double after scaling.
//
// Reading (read_mdl): every POLYGON_LIST of a file and of the files it includes
// (INCLUDE_FILE, relative to the including file), with its DEFINE_SURFACE_REGIONS
// (ELEMENT_LIST / INCLUDE_ELEMENTS, `a TO b` ranges, INCLUDE_REGION, EXCLUDE_ELEMENTS,
// EXCLUDE_REGION) and REMOVE_ELEMENTS. Other statements are skipped. Elements that are not
// triangles, indices out of range, numbers MCell would not take and unsupported constructs
// (arithmetic in VERTEX_LIST, TRANSLATE/SCALE/ROTATE of a polygon list) are InvalidInput
// naming the file and line.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "model/surface_mesh.h"

namespace um {

struct MdlRegion {
  std::string name;
  std::vector<std::uint32_t> triangles;  ///< indices into the object's triangles, ascending
};

/// An object to write: the mesh is borrowed and must outlive the call.
struct MdlObjectView {
  std::string name;
  const SurfaceMesh* mesh = nullptr;
  std::vector<MdlRegion> regions;
};

struct MdlWriteOptions {
  double microns_per_unit = 1.0;  ///< scale from the mesh's units to MCell's microns
  int iterations = 1000;          ///< written to Scene.main.mdl
  double time_step = 1e-6;        ///< seconds, written to Scene.main.mdl
  std::string header;             ///< comment lines at the top of each file (provenance)
};

struct MdlWriteResult {
  std::vector<std::filesystem::path> files;
  std::vector<std::string> object_names;  ///< the MDL name of each input object, in order
  std::vector<std::string> renamed;       ///< "original -> written" for every changed name
};

/// Writes the three files into `dir` (created if missing). Throws IoError, and
/// std::invalid_argument for a missing mesh, a non-finite coordinate or a region index out of
/// range.
MdlWriteResult write_mdl(const std::vector<MdlObjectView>& objects, const std::filesystem::path& dir,
                         const MdlWriteOptions& options = {});

struct MdlObject {
  std::string name;
  SurfaceMesh mesh;
  std::vector<MdlRegion> regions;  ///< the user-defined regions (not the implicit ALL)
  std::filesystem::path file;      ///< where the POLYGON_LIST was defined
  int line = 0;
};

/// Reads every POLYGON_LIST of an MDL file and its includes, in the order MCell meets them.
std::vector<MdlObject> read_mdl(const std::filesystem::path& path);

/// The MDL identifier for `name`: characters other than letters, digits and '_' become '_', a
/// leading non-letter gets the prefix "o_", a keyword gets the suffix "_" ; then "_2", "_3"...
/// until it is not in `taken`. The result is added to `taken`.
std::string mdl_identifier(const std::string& name, std::vector<std::string>& taken);

/// The MDL names write_mdl gives objects with these names, in this order.
std::vector<std::string> mdl_object_names(const std::vector<std::string>& names);

/// Microns per series unit for RECONSTRUCT's unit names ("microns", "nm", ...); 0 if unknown.
double microns_per_unit(const std::string& units);

}  // namespace um
