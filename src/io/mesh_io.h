#pragma once
// Surface-mesh files: OBJ, OFF, PLY, STL readers and writers, and a reader for the Kinney
// `.mesh` format of the MCell mesh tools ("Vertex <id> x y z" / "Face <id> a b c", ids 1-based),
// and MCell MDL (.mdl: every POLYGON_LIST, see io/mdl_io.h; regions are not kept here).
//
// Reading: the format is chosen by the file extension (case-insensitive). Every malformed
// input throws um::InvalidInput naming the file and the 1-based line (text formats) or, for
// binary bodies, line 0 and "at byte N" in the message. Unreadable files throw um::IoError.
//  * OBJ: `v x y z [w]` (w divides), `f` with `i`, `i/t`, `i//n`, `i/t/n` and negative
//    (relative) indices; polygons are fan-triangulated from their first corner. An object
//    starts at each `o` or `g` line; groups without faces are dropped. Each object holds the
//    vertices its faces use, in file order. A file with vertices but no face gives one object
//    with all vertices. Faces before any `o`/`g` belong to an object named after the file stem.
//  * OFF: `OFF`, `COFF`, `NOFF`, `CNOFF`, `STOFF`, `4OFF` headers (counts may share the header
//    line), `#` comments anywhere; first three numbers of a vertex line are x y z (4OFF: x y z w).
//  * PLY: ascii, binary_little_endian, binary_big_endian; vertex x y z of any scalar type;
//    face list `vertex_indices` or `vertex_index` of any integer count/index types; other
//    elements and properties are skipped.
//  * STL: binary when the file size is exactly 84 + 50·n (n from bytes 80..83), else ASCII
//    (must start with `solid`). Exactly equal corners are merged (so -0 == +0). Each ASCII
//    `solid` is one object.
//  * A triangle that names the same vertex twice (any format; in STL after merging) cannot be
//    stored in a SurfaceMesh as is: it is kept with an extra vertex at the same position, so
//    that verify reports it as a degenerate triangle (and its edges as boundary edges) instead
//    of the reader dropping it silently. An index out of range is InvalidInput.
//
// Writing: OBJ numbers are the shortest strings that read back to the same double
// (std::to_chars), so OBJ and OFF round trips are bit-exact. PLY is written binary little
// endian with `double` coordinates (bit-exact too) and `uchar`/`int` face lists. STL is binary
// float32 by definition: coordinates round to the nearest float. Writers throw um::IoError.
#include <filesystem>
#include <string>
#include <vector>

#include "model/mesh_pieces.h"
#include "model/surface_mesh.h"

namespace um {

struct NamedMesh {
  std::string name;
  SurfaceMesh mesh;
};

/// Reads every object of a mesh file (.obj, .off, .ply, .stl, .mesh, .mdl).
std::vector<NamedMesh> read_meshes(const std::filesystem::path& path);

/// One `o NAME` group per object, 1-based indices, shortest round-trip numbers.
void write_obj(const std::vector<const NamedMesh*>& meshes, const std::filesystem::path& path);
/// The welded surface of `pieces` as one mesh file of `format` (obj, off, ply, stl), written
/// piece by piece (the faces go to a second file beside it and are appended): the same bytes as
/// write_obj / write_off / write_ply / write_stl of weld_pieces(pieces), without the surface in
/// memory. Written to PATH.partial and renamed, as write_file does; nothing is left on error.
void write_mesh_pieces(const std::string& name, const WeldedPieces& pieces, const std::filesystem::path& path,
                       const std::string& format);
/// OFF without comments: `OFF`, `NV NF 0`, vertices, `3 a b c` faces.
void write_off(const NamedMesh& mesh, const std::filesystem::path& path);
/// An int per triangle written as a PLY face property (e.g. `section`: the cable section a
/// triangle belongs to).
struct PlyFaceLabels {
  std::string name;
  std::vector<std::int32_t> values;
};
/// Binary little-endian PLY, double x y z, `list uchar int vertex_indices`, and with `labels`
/// one more face property `int NAME`.
void write_ply(const NamedMesh& mesh, const std::filesystem::path& path, const PlyFaceLabels* labels = nullptr);
/// Binary STL (float32), header not starting with "solid", facet normals by the right-hand rule.
void write_stl(const NamedMesh& mesh, const std::filesystem::path& path);

}  // namespace um
