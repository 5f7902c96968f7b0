#pragma once
// The section-by-section readers behind stream_any (readers.h); read_reconstruct and
// read_label_volume are these with a visitor that keeps every section.
#include <filesystem>

#include "io/readers.h"

namespace um::detail {

/// threads: files parsed at once (0: one per core, at most 8).
StreamedSeries stream_reconstruct(const std::filesystem::path& ser, const SectionVisitor& visit, Progress& progress,
                                  std::size_t threads = 0, const SharedReading* shared = nullptr);
/// threads: slices traced at once (0: two when there are two cores).
StreamedSeries stream_label_volume(const std::filesystem::path& path, const LabelVolumeOptions& options,
                                   const SectionVisitor& visit, Progress& progress, std::size_t threads = 0,
                                   const SharedReading* shared = nullptr);

/// Puts the visited sections' contours into the header's sections: the whole series.
Series assemble(StreamedSeries&& streamed, std::vector<std::vector<Contour>>&& contours_by_item);

}  // namespace um::detail
