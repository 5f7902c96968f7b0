#pragma once
// Reconstruction of a whole series in blocks of slabs (issue 11): each block is tiled, separated
// and certified on its own, written to disk and released, so that the memory of those stages is
// bounded by a block, not by the series; a re-run reuses the blocks already on disk (a killed run
// is resumed), and `only` computes part of them (one task of a batch scheduler's array job).
//
// A block owns a run of slabs (the slab between sections s and s+1 is slab s; slab -1 holds the
// caps below the first section and slab n-1 those above the last) and computes them together with
// `halo` sections on each side, whose results it throws away: the tiler's crossing points and the
// separation's clamps reach a few slabs, so a block sees what acts on its own slabs. That this was
// enough is checked, not assumed: every block also keeps the slabs just above its own (those
// within δ of its top plane) and the merge compares them, triangle for triangle, with what the
// block owning them made; a difference is reported per object and slab (re-run with a larger
// halo). The forest certificate is made per block over its own slabs and those above, so every
// triangle pair closer than δ is checked exactly once; the per-object certificates are made on
// the merged surfaces.
//
// The input is read one section at a time (SectionReader): each section is selected, curated
// and its contours spooled to a file in the blocks folder, so the series is never held; MPI
// ranks (`synchronize` set) curate and settle their share and read each other's spools.
//
// The result depends only on the input and on slabs_per_block and halo, not on the number of
// threads or ranks nor on which blocks a run computed and which it reused.
#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "io/readers.h"
#include "ops/reconstruct.h"

namespace um::ops {

struct BlockOptions {
  std::size_t slabs_per_block = 16;  ///< slabs a block owns (its memory grows with it)
  /// Sections computed beyond each side of a block and dropped. 0 is too few (excel in blocks of
  /// 4: 164 object slabs where blocks disagree); 1 and 2 gave the whole run's triangles on excel,
  /// 2 on gala test (and 4 on pinky40): 2 keeps a margin.
  std::size_t halo = 2;
  /// Where the block files and manifest.json go (created if missing). A manifest of another
  /// input or other options makes the blocks there stale: they are removed and computed anew.
  std::filesystem::path directory;
  /// Compute only the blocks first..last (inclusive, 0-based); the merge runs only when every
  /// block is then on disk.
  std::optional<std::pair<std::size_t, std::size_t>> only;
  /// Several processes sharing `directory` (MPI ranks): this one is `rank` of `ranks` and
  /// computes the blocks k with k % ranks == rank; rank 0 alone prepares the folder (manifest,
  /// stale blocks removed). With `synchronize` (a barrier over the ranks: MPI) the ranks also
  /// share the curation, the settling and, when write_object is set, the merge (objects i with
  /// i % ranks == rank, whose reports go to rank 0 through the folder); else rank 0 merges.
  /// Only rank 0's result holds every object's report.
  std::size_t rank = 0, ranks = 1;
  std::function<void()> synchronize;
  /// When set, each merged and certified object that was reconstructed is handed here (object:
  /// its position in `names`, every object of the tiled series in order of first appearance;
  /// called from worker threads, once per object, in no fixed order) as its pieces (one per
  /// block, welded: `surface`; report.tiled.mesh is empty), to be written from them: the result
  /// keeps its figures (ObjectReport::released), so the merge holds only the pieces in hand, and
  /// memory does not grow with the length of an object. Without it, each object's surface is
  /// welded into report.tiled.mesh.
  std::function<void(const std::vector<std::string>& names, std::size_t object, const ObjectReport& report,
                     const WeldedPieces& surface)>
      write_object;
};

/// One block: the slabs it owns and the sections it computes them from (positions in the
/// selected series).
struct BlockSpan {
  std::size_t index = 0;
  long first_slab = 0, end_slab = 0;           ///< owned slabs [first_slab, end_slab)
  std::size_t window_first = 0, window_last = 0;  ///< sections computed (inclusive)
};

/// The blocks of a series of `sections` sections at the given z values. Preconditions:
/// z increasing, slabs_per_block >= 1.
std::vector<BlockSpan> plan_blocks(const std::vector<double>& section_z, std::size_t slabs_per_block,
                                   std::size_t halo);

struct BlockedReconstruction {
  /// Complete (objects merged and certified) only when complete(); otherwise only `curation`.
  ReconstructResult result;
  /// The forest certificate assembled from the blocks (when a gap was given and complete()).
  std::optional<ReconstructedForest> forest;
  std::vector<BlockSpan> plan;
  std::size_t computed = 0, reused = 0;   ///< blocks computed by this run, found on disk
  std::vector<std::size_t> missing;        ///< blocks still to compute (after `only`)
  /// Where neighbouring blocks made different triangles on a slab: "object 'X', slab s (sections
  /// a-b): blocks i and j differ". Empty when every boundary agrees.
  std::vector<std::string> boundary_mismatches;
  double blocks_seconds = 0, merge_seconds = 0, forest_seconds = 0;
  std::size_t largest_block_triangles = 0;  ///< owned triangles of the largest block
  bool merged = false;                      ///< this process merged (rank 0, every block done)
  std::size_t objects_merged = 0;           ///< objects this process merged (and handed to write_object)
  /// The series as read, without contours (sections' metadata, skipped items, warnings): what
  /// report.json states of the input.
  Series series;
  /// Bytes of the contour spools (curated contours and settled outlines) this process wrote to
  /// `directory` (removed at the end, by rank 0 for every rank under MPI): what it did not hold
  /// in memory.
  std::uint64_t spooled_bytes = 0;
  bool complete() const { return missing.empty(); }
};

/// Where the sections come from: a call that reads them and hands each to the visitor
/// (stream_any, stream_series), passing `shared` on (MPI ranks read a share of the section
/// files each; null otherwise). Called once; twice with ReconstructOptions::window (the objects
/// that meet the window are found first, every rank reading every section).
using SectionReader =
    std::function<StreamedSeries(const SectionVisitor& visit, Progress& progress, const SharedReading* shared)>;

/// Reconstructs the series as `reconstruct` does (selection, curation, tiling, separation with
/// options.separation_delta, per-object certificates), block by block, with the same triangles.
/// The sections are read one at a time, selected, curated (curation is per section) and their
/// contours spooled to a file in `blocks.directory`; each object's outlines are then settled
/// (settle_outlines) one object at a time, and each block reads its window of them back; the
/// merge certifies and (write_object) writes each object piece by piece. So the memory is
/// bounded by a block, a few sections and the largest object's settled outlines, not by the
/// series or the length of an object. With forest_delta >= 0 the
/// forest certificate for that gap is made too. Throws what `read` throws, Cancelled,
/// InvalidInput (bad options), IoError (block and spool files).
BlockedReconstruction reconstruct_in_blocks(const SectionReader& read, const ReconstructOptions& options,
                                            double forest_delta, const BlockOptions& blocks, Progress& progress);
/// The same from a series in memory.
BlockedReconstruction reconstruct_in_blocks(const Series& series, const ReconstructOptions& options,
                                            double forest_delta, const BlockOptions& blocks, Progress& progress);

/// The "blocks" object of report.json: the plan, what was computed and reused, mismatches.
std::string blocks_json(const BlockedReconstruction& b, const BlockOptions& options);
/// report.json (report_json's text) with `blocks` (blocks_json's) added as "blocks".
std::string with_blocks(const std::string& report, const std::string& blocks);

}  // namespace um::ops
