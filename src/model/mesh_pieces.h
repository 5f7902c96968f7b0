#pragma once
// One surface held as a sequence of pieces (an object reconstructed in blocks of slabs: one
// piece per block), welded where consecutive pieces meet, without the whole surface in memory.
//
// The welded surface is the one weld_pieces() builds: the pieces' vertices and triangles in
// piece order, except that a vertex of piece k lying exactly on its weld plane (weld_z[k]) at
// the exact position of a vertex of piece k-1 on that plane is that vertex (the first such,
// in piece k-1's order). Vertex and triangle numbers (global numbers) are those of the welded
// surface, so a certificate made piece by piece names the same vertices and triangles as one
// made of the welded surface.
//
// WeldedPieces reads every piece once, in order, to number the vertices; afterwards any piece
// can be read again, with its global numbers, in any order and from any thread. What it keeps
// is per piece: the first global vertex and triangle and the vertices welded to the previous
// piece (the contour on one plane), not the pieces.
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include "model/surface_mesh.h"

namespace um {

struct MeshPieces {
  std::size_t count = 0;
  /// Piece k, 0 <= k < count. Called again for the same k when a pass needs it; must give the
  /// same mesh each time. May be called from several threads.
  std::function<std::shared_ptr<const SurfaceMesh>(std::size_t)> read;
  /// weld_z[k], k >= 1: the plane piece k shares with piece k-1; NaN (or a missing entry) when
  /// the two are not joined (not consecutive blocks).
  std::vector<double> weld_z;

  /// One mesh as a single piece (not copied: `mesh` must outlive the result).
  static MeshPieces of(const SurfaceMesh& mesh);
};

/// A piece with its welded numbering. Local vertex numbers are the piece's own, except where
/// two vertices of the piece weld to the same vertex of the previous piece: then the piece is
/// renumbered compactly, so that local and global numbers always correspond one to one.
struct WeldedPiece {
  std::shared_ptr<const SurfaceMesh> source;  ///< the piece as read
  std::uint32_t first_triangle = 0;           ///< global number of triangles()[0]
  std::uint32_t first_new_vertex = 0;         ///< globals below it belong to earlier pieces

  const std::vector<Vec3>& positions() const { return compact_ ? positions_ : source->positions(); }
  const std::vector<SurfaceMesh::Triangle>& triangles() const {
    return compact_ ? triangles_ : source->triangles();
  }
  std::size_t num_vertices() const { return positions().size(); }
  /// Global number of local vertex v.
  std::uint32_t global(std::uint32_t v) const { return global_.empty() ? first_new_vertex + v : global_[v]; }
  /// v is a vertex of an earlier piece (welded on this piece's lower plane).
  bool imported(std::uint32_t v) const { return global(v) < first_new_vertex; }
  /// v is shared with the next piece (which welds to it on this piece's upper plane).
  bool exported(std::uint32_t v) const { return !exported_.empty() && exported_[v]; }

 private:
  friend class WeldedPieces;
  bool compact_ = false;
  std::vector<Vec3> positions_;
  std::vector<SurfaceMesh::Triangle> triangles_;
  std::vector<std::uint32_t> global_;  ///< empty: global = first_new_vertex + local
  std::vector<char> exported_;
};

class WeldedPieces {
 public:
  explicit WeldedPieces(MeshPieces pieces);
  std::size_t count() const { return pieces_.count; }
  std::size_t vertices() const { return vertices_; }
  std::size_t triangles() const { return triangles_; }
  /// Piece k with its global numbers (reads it again unless there is only one piece).
  WeldedPiece piece(std::size_t k) const;
  /// The box of piece k's vertices (found while numbering: no read).
  const Box3& box(std::size_t k) const { return numbering_.at(k).box; }

 private:
  struct Numbering {
    std::uint32_t first_vertex = 0, first_triangle = 0;
    std::size_t read_vertices = 0, read_triangles = 0;  // as first read: a later read must agree
    Box3 box;
    /// Vertices of the piece welded to the previous piece: (local index in the piece as read,
    /// global number), in the piece's order.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> welded;
    std::vector<std::uint32_t> exported;  ///< globals of this piece the next piece welds to, sorted
  };
  MeshPieces pieces_;
  std::vector<Numbering> numbering_;
  std::size_t vertices_ = 0, triangles_ = 0;
};

/// The welded surface itself (what the certificate of the pieces describes).
SurfaceMesh weld_pieces(const WeldedPieces& pieces);

/// SurfaceMesh::area() and signed_volume() of the welded surface, summed in the same order
/// (the same bits), one pass over the pieces.
std::pair<double, double> area_and_volume(const WeldedPieces& pieces);

}  // namespace um
