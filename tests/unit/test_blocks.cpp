// Reconstruction in blocks of slabs (issue 11): the merged surfaces are the whole-series run's
// (the same triangles), whatever the block size, on one or two threads, computed in one run or
// resumed; the forest certificate made per block agrees with the whole one; a block's work does
// not grow with the series.
#include <algorithm>
#include <functional>
#include <optional>
#include <chrono>
#include <thread>
#include <condition_variable>
#include <atomic>
#include <array>
#include <fstream>
#include <map>
#include <mutex>
#include <tuple>

#include <unistd.h>

#include "algo/phantom.h"
#include "label_images.h"
#include "io/readers.h"
#include "ops/blocks.h"
#include "test_support.h"

using namespace um;

namespace {

constexpr double kDelta = 0.01;

Series phantom(int sections, int axons = 4, std::uint64_t seed = 3) {
  PhantomOptions o;
  o.seed = seed;
  o.sections = sections;
  o.axons = axons;
  o.dendrite_spines = 3;
  o.field_size = 2.0;
  o.points_per_micron = 60;
  o.overlap_pairs = 4;  // traced overlaps: curation and separation have work to do
  return generate_phantom(o);
}

// A mesh's triangles as a sorted list of corner triples, each rotated to its smallest corner:
// the same surface whatever the vertex numbering and triangle order.
using Corners = std::array<std::tuple<double, double, double>, 3>;
std::vector<Corners> triangle_set(const SurfaceMesh& m) {
  std::vector<Corners> out;
  for (const auto& t : m.triangles()) {
    Corners c;
    for (int i = 0; i < 3; ++i) {
      const Vec3& p = m.positions()[t[i]];
      c[i] = {p.x, p.y, p.z};
    }
    std::rotate(c.begin(), std::min_element(c.begin(), c.end()), c.end());
    out.push_back(c);
  }
  std::sort(out.begin(), out.end());
  return out;
}

ops::BlockedReconstruction run_blocks(const Series& s, std::size_t slabs, const std::filesystem::path& dir,
                                      std::size_t threads = 0,
                                      std::optional<std::pair<std::size_t, std::size_t>> only = std::nullopt,
                                      double delta = kDelta) {
  ops::ReconstructOptions o = ops::forest_options(delta);
  o.threads = threads;
  ops::BlockOptions b;
  b.slabs_per_block = slabs;
  b.directory = dir;
  b.only = only;
  Progress p;
  return ops::reconstruct_in_blocks(s, o, delta, b, p);
}

void expect_same_meshes(const ops::ReconstructResult& a, const ops::ReconstructResult& b) {
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_EQ(a.objects[i].name, b.objects[i].name);
    EXPECT_EQ(a.objects[i].tiled.mesh.positions(), b.objects[i].tiled.mesh.positions()) << a.objects[i].name;
    EXPECT_EQ(a.objects[i].tiled.mesh.triangles(), b.objects[i].tiled.mesh.triangles()) << a.objects[i].name;
  }
}

}  // namespace

TEST(Blocks, PlanCoversEverySlabOnceWithItsHalo) {
  std::vector<double> z;
  for (int k = 0; k < 11; ++k) z.push_back(0.05 * k);
  const auto plan = ops::plan_blocks(z, 4, 2);
  ASSERT_EQ(plan.size(), 3u);  // 10 slabs: 4 + 4 + 2
  EXPECT_EQ(plan[0].first_slab, -1);  // the caps below the first section
  EXPECT_EQ(plan[0].end_slab, 4);
  EXPECT_EQ(plan[1].first_slab, 4);
  EXPECT_EQ(plan[2].end_slab, 11);  // the caps above the last section
  EXPECT_EQ(plan[1].window_first, 2u);
  EXPECT_EQ(plan[1].window_last, 10u);
  EXPECT_EQ(plan[2].window_last, 10u);
  EXPECT_THROW(ops::plan_blocks(z, 0, 2), InvalidInput);
}

// Every boundary of 1-slab blocks falls somewhere: on branch points (a03, a05), where a01 ends,
// where a02 is untraced, beside the deliberate overlaps. The merged surfaces must be the very
// triangles of the whole-series run, and certified.
TEST(Blocks, MergedSurfacesAreTheWholeSeriesRunsForEveryBlockSize) {
  const Series s = phantom(24);
  Progress p;
  const ops::ReconstructResult whole = ops::reconstruct(s, ops::forest_options(kDelta), p);
  const ForestCertificate whole_forest = ops::certify_reconstructed_forest(whole, kDelta, p).certificate;
  ASSERT_TRUE(whole_forest.ok());
  for (std::size_t slabs : {1u, 3u, 7u, 40u}) {
    SCOPED_TRACE("slabs per block " + std::to_string(slabs));
    const auto b = run_blocks(s, slabs, um::test::temp_dir("s" + std::to_string(slabs)));
    ASSERT_TRUE(b.complete());
    EXPECT_TRUE(b.boundary_mismatches.empty()) << b.boundary_mismatches.front();
    ASSERT_EQ(b.result.objects.size(), whole.objects.size());
    for (std::size_t i = 0; i < whole.objects.size(); ++i) {
      const ops::ObjectReport& w = whole.objects[i];
      const ops::ObjectReport& o = b.result.objects[i];
      EXPECT_EQ(o.name, w.name);
      EXPECT_TRUE(o.certified()) << o.name << ": " << o.first_problem();
      EXPECT_EQ(o.tiled.mesh.num_vertices(), w.tiled.mesh.num_vertices()) << o.name;
      EXPECT_TRUE(triangle_set(o.tiled.mesh) == triangle_set(w.tiled.mesh)) << o.name;
      // Certified piece by piece, block by block: the certificate of the welded surface.
      const MeshCertificate again = certify_mesh(o.tiled.mesh, p);
      EXPECT_EQ(o.certificate.components, again.components) << o.name;
      EXPECT_EQ(o.certificate.genus, again.genus) << o.name;
      EXPECT_EQ(o.certificate.area, again.area) << o.name;
      EXPECT_EQ(o.certificate.volume, again.volume) << o.name;
      EXPECT_EQ(o.certificate.min_angle_deg, again.min_angle_deg) << o.name;
      EXPECT_EQ(o.certificate.problems, again.problems) << o.name;
      EXPECT_EQ(o.quality.ratio_median, measure_quality(o.tiled.mesh).ratio_median) << o.name;
    }
    ASSERT_TRUE(b.forest);
    const ForestCertificate& fc = b.forest->certificate;
    EXPECT_TRUE(fc.ok());
    EXPECT_EQ(fc.objects, whole_forest.objects);
    EXPECT_EQ(fc.intersecting_object_pairs, 0u);
  }
}

// Label volumes: every section's outlines touch their neighbours' (curated 1.5 δ apart, pinched
// where a cell's own pixels meet at a corner), and every boundary is a section of such contours.
TEST(Blocks, LabelVolumesInOneSlabBlocksAreTheWholeRuns) {
  for (unsigned seed : {1u, 4u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const Series s = um::test::label_image_stack(seed, 7, 20, 5, 0.032);
    Progress p;
    const ops::ReconstructResult whole = ops::reconstruct(s, ops::forest_options(kDelta), p);
    const auto b = run_blocks(s, 1, um::test::temp_dir("labels" + std::to_string(seed)));
    ASSERT_TRUE(b.complete());
    EXPECT_TRUE(b.boundary_mismatches.empty()) << b.boundary_mismatches.front();
    ASSERT_EQ(b.result.objects.size(), whole.objects.size());
    for (std::size_t i = 0; i < whole.objects.size(); ++i) {
      EXPECT_TRUE(b.result.objects[i].certified()) << whole.objects[i].name << ": " << b.result.objects[i].first_problem();
      EXPECT_TRUE(triangle_set(b.result.objects[i].tiled.mesh) == triangle_set(whole.objects[i].tiled.mesh))
          << whole.objects[i].name;
    }
    ASSERT_TRUE(b.forest);
    EXPECT_TRUE(b.forest->certificate.ok());
  }
}

// Cancelled part way: Cancelled is thrown, no partial block file is left, and the next run
// reuses the blocks finished before the cancel and gives the one-shot result.
TEST(Blocks, CancelledRunLeavesCompleteBlocksOnly) {
  const Series s = phantom(20);
  const auto dir = um::test::temp_dir("cancel");
  ops::BlockOptions b;
  b.slabs_per_block = 2;
  b.directory = dir;
  um::test::CancelAt cancel(0.5);
  EXPECT_THROW(ops::reconstruct_in_blocks(s, ops::forest_options(kDelta), kDelta, b, cancel), Cancelled);
  std::size_t blocks = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    EXPECT_NE(e.path().extension(), ".part") << e.path();
    blocks += e.path().extension() == ".bin";
  }
  EXPECT_GT(blocks, 0u);
  const auto resumed = run_blocks(s, 2, dir);
  EXPECT_EQ(resumed.reused, blocks);
  EXPECT_LT(blocks, resumed.plan.size());
  expect_same_meshes(resumed.result, run_blocks(s, 2, um::test::temp_dir("cancel_once")).result);
}

// The block certificate is not a rubber stamp: without separation the forest intersects, and
// the blocks find the same failing pairs, with the same intersection counts, as the whole one.
TEST(Blocks, ForestCertificateFromBlocksFindsWhatTheWholeOneFinds) {
  const Series s = phantom(24);
  ops::ReconstructOptions o;  // neither curated nor separated: the traced overlaps intersect
  Progress p;
  const ops::ReconstructResult whole = ops::reconstruct(s, o, p);
  const ops::ReconstructedForest wf = ops::certify_reconstructed_forest(whole, kDelta, p);
  ASSERT_FALSE(wf.certificate.ok());
  ops::BlockOptions bo;
  bo.slabs_per_block = 3;
  bo.directory = um::test::temp_dir("b");
  const auto b = ops::reconstruct_in_blocks(s, o, kDelta, bo, p);
  ASSERT_TRUE(b.forest);
  const ForestCertificate& bc = b.forest->certificate;
  EXPECT_EQ(bc.intersecting_object_pairs, wf.certificate.intersecting_object_pairs);
  EXPECT_EQ(bc.intersecting_triangle_pairs, wf.certificate.intersecting_triangle_pairs);
  EXPECT_EQ(bc.pairs_below_delta, wf.certificate.pairs_below_delta);
  auto named = [](const ops::ReconstructedForest& f) {
    std::vector<std::tuple<std::string, std::string, std::size_t, double>> out;
    for (const ForestPair& q : f.certificate.failing)
      out.emplace_back(f.names[q.a], f.names[q.b], q.intersecting_pairs, q.min_gap);
    std::sort(out.begin(), out.end());
    return out;
  };
  EXPECT_EQ(named(*b.forest), named(wf));
}

TEST(Blocks, SameOnOneAndTwoThreads) {
  const Series s = phantom(20);
  const auto one = run_blocks(s, 4, um::test::temp_dir("t1"), 1);
  const auto two = run_blocks(s, 4, um::test::temp_dir("t2"), 2);
  expect_same_meshes(one.result, two.result);
}

// A batch of blocks, then the rest: the blocks on disk are reused and the result is the one-shot
// run's, byte for byte. A damaged block file is computed again; other options make them stale.
TEST(Blocks, ResumedRunGivesTheOneShotResult) {
  const Series s = phantom(20);
  const auto dir = um::test::temp_dir("resume");
  const auto part = run_blocks(s, 4, dir, 0, std::make_pair(std::size_t(1), std::size_t(2)));
  EXPECT_FALSE(part.complete());
  EXPECT_EQ(part.computed, 2u);
  EXPECT_TRUE(part.result.objects.empty());
  EXPECT_EQ(part.missing.front(), 0u);
  const auto rest = run_blocks(s, 4, dir);
  ASSERT_TRUE(rest.complete());
  EXPECT_EQ(rest.reused, 2u);
  EXPECT_EQ(rest.computed, rest.plan.size() - 2);
  const auto once = run_blocks(s, 4, um::test::temp_dir("once"));
  expect_same_meshes(rest.result, once.result);

  // Truncated (a disk filled up while it was written): computed again, same result.
  const auto file = dir / "block_00001.bin";
  std::filesystem::resize_file(file, std::filesystem::file_size(file) / 2);
  const auto repaired = run_blocks(s, 4, dir);
  EXPECT_EQ(repaired.computed, 1u);
  expect_same_meshes(repaired.result, once.result);

  // Another gap: nothing on disk belongs to it.
  const auto other = run_blocks(s, 4, dir, 0, std::nullopt, 2 * kDelta);
  EXPECT_EQ(other.reused, 0u);
  EXPECT_EQ(other.computed, other.plan.size());
}

// A block's work is bounded by its slabs: twice the sections, the same largest block.
TEST(Blocks, LargestBlockDoesNotGrowWithTheSeries) {
  const auto small = run_blocks(phantom(24), 6, um::test::temp_dir("24"));
  const auto large = run_blocks(phantom(48), 6, um::test::temp_dir("48"));
  std::size_t small_total = 0, large_total = 0;
  for (const auto& o : small.result.objects) small_total += o.tiled.mesh.num_triangles();
  for (const auto& o : large.result.objects) large_total += o.tiled.mesh.num_triangles();
  EXPECT_GT(large_total, 1.4 * small_total);
  EXPECT_LT(large.largest_block_triangles, 1.4 * small.largest_block_triangles);
  EXPECT_GE(large.plan.size(), 2 * small.plan.size() - 1);
}

TEST(Blocks, BadOptionsAreRefusedWithMessages) {
  const Series s = phantom(12);
  try {
    run_blocks(s, 4, um::test::temp_dir("bad"), 0, std::make_pair(std::size_t(7), std::size_t(9)));
    FAIL() << "blocks outside the plan were accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("outside the plan"), std::string::npos) << e.what();
  }
  EXPECT_THROW(run_blocks(s, 0, um::test::temp_dir("zero")), InvalidInput);
}

namespace {
// The phantom as RECONSTRUCT files, with a stray copy of one section file (same Section index:
// a duplicate, reported and left out) so that the reader's items are not its sections.
std::filesystem::path phantom_files(const Series& s, const std::string& tag) {
  const auto dir = um::test::temp_dir(tag);
  Progress p;
  write_reconstruct(s, dir, "phantom", p);
  const int index = s.sections[5].index;
  std::filesystem::copy_file(dir / ("phantom." + std::to_string(index)), dir / "phantom.9000");
  return dir / "phantom.ser";
}
}  // namespace

// Read section by section (stream_any), a series gives the sections read_any gives: the same
// metadata, every section's contours visited once, the duplicate reported the same way.
TEST(Blocks, StreamedSectionFilesAreWhatReadAnyReads) {
  const auto ser = phantom_files(phantom(12), "stream_read");
  Progress p;
  const Series whole = read_any(ser, p);
  std::mutex mutex;
  std::map<std::size_t, std::vector<Contour>> visited;
  const StreamedSeries s = stream_any(ser, [&](std::size_t item, Section&& sec) {
    std::lock_guard<std::mutex> lock(mutex);
    EXPECT_TRUE(visited.emplace(item, std::move(sec.contours)).second) << "item " << item << " visited twice";
  }, p);
  ASSERT_EQ(s.header.sections.size(), whole.sections.size());
  EXPECT_EQ(visited.size(), whole.sections.size() + 1);  // the duplicate too
  EXPECT_EQ(s.header.skipped.size(), whole.skipped.size());
  EXPECT_EQ(s.header.warnings, whole.warnings);
  EXPECT_EQ(s.header.z_rule, whole.z_rule);
  for (std::size_t k = 0; k < whole.sections.size(); ++k) {
    EXPECT_EQ(s.header.sections[k].index, whole.sections[k].index);
    EXPECT_EQ(s.header.sections[k].z, whole.sections[k].z);
    EXPECT_TRUE(s.header.sections[k].contours.empty());
    const auto& got = visited.at(s.item_of[k]);
    ASSERT_EQ(got.size(), whole.sections[k].contours.size()) << "section " << whole.sections[k].index;
    for (std::size_t c = 0; c < got.size(); ++c) {
      EXPECT_EQ(got[c].name, whole.sections[k].contours[c].name);
      EXPECT_EQ(got[c].points, whole.sections[k].contours[c].points);
    }
  }
}

// Streamed from the files with a selection (objects, sections, window: the objects meeting it
// are found in a first pass), curated section by section and spooled: the run gives the
// whole-series run's triangles and curation figures, holds no spool file afterwards, and says
// what it spooled.
TEST(Blocks, StreamedFromSectionFilesIsTheWholeSeriesRun) {
  Series s = phantom(20);
  // Two self-crossing (bow-tie) traces, each on two sections, the one whose name sorts last on
  // the lower sections: their repair warnings name the contour's line, and curate() lists them
  // object by object, not section by section.
  for (const auto& [name, first] : {std::pair<std::string, std::size_t>{"zz_bowtie", 3}, {"aa_bowtie", 6}})
    for (std::size_t k = first; k < first + 2; ++k) {
      Contour c = s.sections[k].contours.front();
      c.name = name;
      c.points = {{5.0, 5.0}, {5.3, 5.3}, {5.3, 5.0}, {5.0, 5.3}};
      c.stored_points.clear();
      c.transform = SectionTransform::identity();
      s.sections[k].contours.push_back(c);
    }
  const auto ser = phantom_files(s, "stream_run");
  Progress p;
  const Series read_whole = read_any(ser, p);
  struct Case {
    std::string what, objects;
    std::optional<int> first, last;
    bool window = false;
  };
  std::size_t all_objects = 0;
  for (const Case& c : {Case{"all"}, Case{"objects a0[1-3]|d", "a0[1-3]|d"}, Case{"sections", "", 3, 15},
                        Case{"window", "", std::nullopt, std::nullopt, true}}) {
    SCOPED_TRACE(c.what);
    ops::ReconstructOptions o = ops::forest_options(kDelta);
    o.objects_regex = c.objects;
    o.first_section = c.first;
    o.last_section = c.last;
    if (c.window) {
      Box2 w;
      w.extend(Vec2{0.0, 0.0});
      w.extend(Vec2{0.7, 0.7});
      o.window = w;
    }
    const ops::ReconstructResult whole = ops::reconstruct(read_whole, o, p);
    ops::BlockOptions b;
    b.slabs_per_block = 4;
    b.directory = um::test::temp_dir("stream_run_" + std::to_string(c.first.value_or(0)) + c.objects.substr(0, 2) +
                                     (c.window ? "w" : ""));
    const auto got = ops::reconstruct_in_blocks(
        [&](const SectionVisitor& v, Progress& q, const SharedReading* sh) { return stream_any(ser, v, q, {}, 0, sh); }, o, kDelta, b, p);
    ASSERT_TRUE(got.complete());
    EXPECT_TRUE(got.boundary_mismatches.empty());
    EXPECT_GT(got.spooled_bytes, 0u);
    EXPECT_EQ(got.result.sections_used, whole.sections_used);
    EXPECT_EQ(got.series.skipped.size(), read_whole.skipped.size());
    for (const auto& e : std::filesystem::directory_iterator(b.directory))
      EXPECT_EQ(e.path().string().find("spool"), std::string::npos) << e.path();
    ASSERT_EQ(got.result.objects.size(), whole.objects.size());
    // The selections choose some objects, not all (else they test nothing).
    if (c.what == "all") all_objects = whole.objects.size();
    if (!c.objects.empty() || c.window) {
      EXPECT_GT(whole.objects.size(), 0u);
      EXPECT_LT(whole.objects.size(), all_objects);
    }
    for (std::size_t i = 0; i < whole.objects.size(); ++i) {
      EXPECT_EQ(got.result.objects[i].name, whole.objects[i].name);
      EXPECT_TRUE(got.result.objects[i].certified()) << whole.objects[i].name;
      EXPECT_TRUE(triangle_set(got.result.objects[i].tiled.mesh) == triangle_set(whole.objects[i].tiled.mesh))
          << whole.objects[i].name;
    }
    ASSERT_TRUE(got.result.curation && whole.curation);
    EXPECT_EQ(got.result.curation->changes.size(), whole.curation->changes.size());
    EXPECT_EQ(got.result.curation->close_pairs, whole.curation->close_pairs);
    EXPECT_EQ(got.result.curation->objects_removed, whole.curation->objects_removed);
    EXPECT_NEAR(got.result.curation->area_removed, whole.curation->area_removed, 1e-12);
    EXPECT_EQ(got.result.curation->warnings, whole.curation->warnings);
    if (c.what == "all") {  // the bow-ties are there and warned of, with their lines
      ASSERT_GE(whole.curation->warnings.size(), 4u);
      EXPECT_EQ(whole.curation->warnings.front().rfind("'aa_bowtie'", 0), 0u) << whole.curation->warnings.front();
      EXPECT_NE(whole.curation->warnings.front().find("line"), std::string::npos) << whole.curation->warnings.front();
    }
    for (std::size_t i = 0; i < whole.objects.size(); ++i)
      EXPECT_EQ(got.result.objects[i].tiled.warnings, whole.objects[i].tiled.warnings) << whole.objects[i].name;
    EXPECT_EQ(got.result.curation->remaining.size(), 0u);
  }
}

// Ranks of one run sharing a folder, here threads of one process with a barrier between them
// (what MPI gives the CLI): each parses only its share of the section files (the others' index
// and thickness come through the folder), curates and settles its share, and merges and writes
// its share of the objects. Rank 0's result is the single process's, for the series as files
// (with a duplicate section) and for a label volume, whose slices each rank reads a share of.
class ThreadBarrier {
 public:
  explicit ThreadBarrier(std::size_t n) : n_(n) {}
  void wait() {
    std::unique_lock<std::mutex> lock(m_);
    const std::size_t generation = generation_;
    if (++count_ == n_) {
      count_ = 0;
      ++generation_;
      cv_.notify_all();
      return;
    }
    if (!cv_.wait_for(lock, std::chrono::seconds(120), [&] { return generation_ != generation; }))
      throw std::runtime_error("a rank did not reach the barrier");
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  std::size_t n_, count_ = 0, generation_ = 0;
};

// reconstruct_in_blocks as `ranks` threads sharing `dir` with a barrier between them (the
// forest options on one thread each); `setup` completes each rank's options, `read` reads for a
// rank. Returns each rank's result, or its error in `failures`.
std::vector<std::optional<ops::BlockedReconstruction>> run_thread_ranks(
    std::size_t ranks, const std::filesystem::path& dir, const std::function<void(ops::BlockOptions&)>& setup,
    const std::function<StreamedSeries(std::size_t rank, const SectionVisitor&, Progress&, const SharedReading*)>& read,
    std::vector<std::string>& failures) {
  ThreadBarrier barrier(ranks);
  std::vector<std::optional<ops::BlockedReconstruction>> got(ranks);
  failures.assign(ranks, "");
  std::vector<std::thread> threads;
  for (std::size_t r = 0; r < ranks; ++r)
    threads.emplace_back([&, r] {
      try {
        ops::BlockOptions b;
        b.slabs_per_block = 3;
        b.directory = dir;
        b.rank = r;
        b.ranks = ranks;
        b.synchronize = [&] { barrier.wait(); };
        setup(b);
        ops::ReconstructOptions o = ops::forest_options(kDelta);
        o.threads = 1;
        Progress q;
        got[r] = ops::reconstruct_in_blocks(
            [&, r](const SectionVisitor& v, Progress& pq, const SharedReading* sh) { return read(r, v, pq, sh); }, o,
            kDelta, b, q);
      } catch (const std::exception& e) {
        failures[r] = e.what();
      }
    });
  for (auto& t : threads) t.join();
  return got;
}

TEST(Blocks, RanksSharingTheReadingGiveTheSingleProcessResult) {
  namespace fs = std::filesystem;
  const auto ser = phantom_files(phantom(16), "ranks_series");
  // A small label volume (NRRD, read slice by slice): three cells that touch, over 9 slices.
  const fs::path nrrd = um::test::temp_dir("ranks_volume") / "labels.nrrd";
  {
    const int nx = 28, ny = 24, nz = 9;
    std::string bytes = "NRRD0004\ntype: uint16\ndimension: 3\nsizes: " + std::to_string(nx) + " " + std::to_string(ny) +
                        " " + std::to_string(nz) + "\nspacings: 0.032 0.032 0.04\nencoding: raw\nendian: little\n\n";
    for (int z = 0; z < nz; ++z)
      for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
          const double r = 5.0 + (z % 3);
          std::uint16_t label = 0;
          if ((x - 8) * (x - 8) + (y - 8) * (y - 8) < r * r) label = 1;
          else if ((x - 19) * (x - 19) + (y - 9) * (y - 9) < 30) label = 2;
          else if (y >= 15 && y < 21 && x >= 4 && x < 24 && z >= 2) label = 3;
          bytes.push_back(static_cast<char>(label & 0xff));
          bytes.push_back(static_cast<char>(label >> 8));
        }
    std::ofstream(nrrd, std::ios::binary) << bytes;
  }
  for (const fs::path& input : {ser, nrrd}) {
    SCOPED_TRACE(input.filename().string());
    const ops::ReconstructOptions o = ops::forest_options(kDelta);
    Progress p;
    ops::BlockOptions single;
    single.slabs_per_block = 3;
    single.directory = um::test::temp_dir("ranks_single");
    std::atomic<int> parsed_single{0};
    const auto one = ops::reconstruct_in_blocks(
        [&](const SectionVisitor& v, Progress& q, const SharedReading* sh) {
          return stream_any(input, [&](std::size_t i, Section&& sec) { ++parsed_single; v(i, std::move(sec)); }, q, {}, 0, sh);
        },
        o, kDelta, single, p);
    ASSERT_TRUE(one.complete());

    constexpr std::size_t kRanks = 3;
    const fs::path shared_dir = um::test::temp_dir("ranks_shared");
    std::vector<std::string> failures;
    std::vector<std::atomic<int>> parsed(kRanks);
    std::mutex written_mutex;
    std::map<std::size_t, std::size_t> written;  // object -> rank
    const auto got = run_thread_ranks(
        kRanks, shared_dir,
        [&](ops::BlockOptions& b) {
          b.write_object = [&, r = b.rank](const std::vector<std::string>&, std::size_t i, const ops::ObjectReport&,
                                           const WeldedPieces& surface) {
            EXPECT_GT(surface.triangles(), 0u);
            std::lock_guard<std::mutex> lock(written_mutex);
            EXPECT_TRUE(written.emplace(i, r).second) << "object " << i << " written twice";
          };
        },
        [&](std::size_t r, const SectionVisitor& v, Progress& pq, const SharedReading* sh) {
          EXPECT_NE(sh, nullptr);
          return stream_any(input, [&](std::size_t i, Section&& sec) { ++parsed[r]; v(i, std::move(sec)); }, pq, {}, 1, sh);
        },
        failures);
    for (std::size_t r = 0; r < kRanks; ++r) ASSERT_EQ(failures[r], "") << "rank " << r;
    // Each item was parsed by one rank only.
    int total = 0;
    for (std::size_t r = 0; r < kRanks; ++r) {
      EXPECT_GT(parsed[r].load(), 0) << "rank " << r;
      EXPECT_LT(parsed[r].load(), parsed_single.load()) << "rank " << r << " parsed every section";
      total += parsed[r];
    }
    EXPECT_EQ(total, parsed_single.load());
    // Every object merged and written once, by the rank that owns it.
    EXPECT_EQ(written.size(), one.result.objects.size());
    for (const auto& [i, r] : written) EXPECT_EQ(i % kRanks, r);
    const ops::BlockedReconstruction& zero = *got[0];
    ASSERT_TRUE(zero.merged);
    EXPECT_EQ(zero.series.sections.size(), one.series.sections.size());
    for (std::size_t k = 0; k < one.series.sections.size() && k < zero.series.sections.size(); ++k) {
      EXPECT_EQ(zero.series.sections[k].index, one.series.sections[k].index);
      EXPECT_EQ(zero.series.sections[k].z, one.series.sections[k].z);
      EXPECT_EQ(zero.series.sections[k].thickness, one.series.sections[k].thickness);
      EXPECT_EQ(zero.series.sections[k].source_file, one.series.sections[k].source_file);
    }
    ASSERT_EQ(zero.series.skipped.size(), one.series.skipped.size());
    for (std::size_t k = 0; k < one.series.skipped.size(); ++k) {
      EXPECT_EQ(zero.series.skipped[k].file, one.series.skipped[k].file);
      EXPECT_EQ(zero.series.skipped[k].reason, one.series.skipped[k].reason);
    }
    EXPECT_EQ(zero.series.warnings, one.series.warnings);
    ASSERT_EQ(zero.result.objects.size(), one.result.objects.size());
    for (std::size_t i = 0; i < one.result.objects.size(); ++i) {
      EXPECT_EQ(zero.result.objects[i].name, one.result.objects[i].name);
      EXPECT_EQ(zero.result.objects[i].certificate.problems, one.result.objects[i].certificate.problems);
      EXPECT_EQ(zero.result.objects[i].figures().area, one.result.objects[i].figures().area);
      EXPECT_EQ(zero.result.objects[i].figures().volume, one.result.objects[i].figures().volume);
      EXPECT_EQ(zero.result.objects[i].figures().triangles, one.result.objects[i].figures().triangles);
      EXPECT_EQ(zero.result.objects[i].quality.ratio_median, one.result.objects[i].quality.ratio_median);
    }
    ASSERT_TRUE(zero.forest && one.forest);
    EXPECT_EQ(zero.forest->certificate.ok(), one.forest->certificate.ok());
    EXPECT_EQ(zero.forest->certificate.objects, one.forest->certificate.objects);
    for (const auto& e : fs::directory_iterator(shared_dir))
      EXPECT_EQ(e.path().string().find("spool"), std::string::npos) << "left behind: " << e.path();
  }
}

// Ranks computing only some blocks (--blocks A:B with --mpi): all agree the run is incomplete
// (rank 0's view decides), none merges, all return, and no hand-over file is left; the next run
// of all blocks reuses them and merges.
TEST(Blocks, RanksOnPartOfThePlanAllStopAndLeaveNoHandOverFiles) {
  namespace fs = std::filesystem;
  const auto ser = phantom_files(phantom(16), "ranks_part_series");
  const fs::path dir = um::test::temp_dir("ranks_part");
  auto run = [&](std::optional<std::pair<std::size_t, std::size_t>> only) {
    std::vector<std::string> failures;
    const auto got = run_thread_ranks(
        2, dir, [&](ops::BlockOptions& b) { b.only = only; },
        [&](std::size_t, const SectionVisitor& v, Progress& pq, const SharedReading* sh) {
          return stream_any(ser, v, pq, {}, 1, sh);
        },
        failures);
    for (std::size_t r = 0; r < failures.size(); ++r) EXPECT_EQ(failures[r], "") << "rank " << r;
    return got;
  };
  const auto part = run(std::make_pair(std::size_t{0}, std::size_t{1}));
  ASSERT_TRUE(part[0] && part[1]);
  EXPECT_FALSE(part[0]->complete());
  EXPECT_EQ(part[0]->missing, part[1]->missing);
  EXPECT_EQ(part[0]->computed + part[1]->computed, 2u);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find("spool"), std::string::npos) << "left behind: " << e.path();
  const auto all = run(std::nullopt);
  ASSERT_TRUE(all[0] && all[1]);
  EXPECT_TRUE(all[0]->complete());
  EXPECT_TRUE(all[0]->merged);
  EXPECT_EQ(all[0]->reused + all[1]->reused, 2u);
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().string().find("spool"), std::string::npos) << "left behind: " << e.path();
}

// A damaged section file met while streaming: the run stops with the reader's error, naming the
// file and line, and leaves no spool behind (nor any block).
TEST(Blocks, DamagedSectionFileWhileStreamingIsNamedAndLeavesNoSpool) {
  const Series s = phantom(12);
  const auto ser = phantom_files(s, "stream_damaged");
  const auto damaged = ser.parent_path() / ("phantom." + std::to_string(s.sections[7].index));
  {
    std::ofstream f(damaged, std::ios::app);
    f << "<Contour name=\"broken\" points=\"1 2,\n";  // unterminated: not well-formed XML
  }
  ops::BlockOptions b;
  b.slabs_per_block = 4;
  b.directory = um::test::temp_dir("stream_damaged_out");
  Progress p;
  try {
    ops::reconstruct_in_blocks([&](const SectionVisitor& v, Progress& q, const SharedReading* sh) { return stream_any(ser, v, q, {}, 0, sh); },
                               ops::forest_options(kDelta), kDelta, b, p);
    ADD_FAILURE() << "a damaged section file was accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(damaged.filename().string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not well-formed XML"), std::string::npos) << e.what();
  }
  for (const auto& e : std::filesystem::directory_iterator(b.directory))
    ADD_FAILURE() << "left behind: " << e.path();
}

// A killed run's spools (named by process and host) are removed by the next run on that host
// when their process is gone; another host's are left alone (its run may still be going).
TEST(Blocks, StaleSpoolsOfDeadProcessesAreRemoved) {
  char host[256] = {};
  ASSERT_EQ(gethostname(host, sizeof host - 1), 0);
  const auto dir = um::test::temp_dir("stale_spools");
  std::filesystem::create_directories(dir / "blocks");
  // pid 4194304 is above Linux's largest (pid_max is at most 2^22), so no process has it.
  const auto dead = dir / "blocks" / ("spool-4194304-r0-of-1@" + std::string(host) + ".curated");
  const auto other = dir / "blocks" / "spool-4194304-r0-of-1@another-host.example.curated";
  std::ofstream(dead) << "x";
  std::ofstream(other) << "x";
  const auto b = run_blocks(phantom(8), 4, dir / "blocks");
  ASSERT_TRUE(b.complete());
  EXPECT_FALSE(std::filesystem::exists(dead));
  EXPECT_TRUE(std::filesystem::exists(other));
}
