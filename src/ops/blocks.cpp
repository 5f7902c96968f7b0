#include "ops/blocks.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <tuple>

#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "core/errors.h"
#include "core/parallel.h"
#include "io/text_scan.h"

namespace um::ops {
namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'U', 'M', 'B', 'L', 'O', 'C', 'K', '1'};

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// FNV-1a, 64 bits: the fingerprint of the input and options, and of a slab's triangles.
struct Fnv {
  std::uint64_t h = 1469598103934665603ULL;
  void bytes(const void* p, std::size_t n) {
    const auto* c = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ c[i]) * 1099511628211ULL;
  }
  void num(double v) { bytes(&v, sizeof v); }
  void num(std::uint64_t v) { bytes(&v, sizeof v); }
  void str(const std::string& s) {
    num(static_cast<std::uint64_t>(s.size()));
    bytes(s.data(), s.size());
  }
};

// The slab of a triangle: the one its centroid's height falls in (section vertices lie exactly on
// their planes and every other vertex strictly between two of them, or beyond the ends for caps).
long slab_of(const std::vector<double>& planes, double z) {
  return static_cast<long>(std::upper_bound(planes.begin(), planes.end(), z) - planes.begin()) - 1;
}

bool lex_less3(const Vec3& a, const Vec3& b) {
  return std::tie(a.x, a.y, a.z) < std::tie(b.x, b.y, b.z);
}

// The triangles as a set, independent of vertex numbering and triangle order: each triangle
// rotated to start at its smallest corner (orientation kept), the list sorted, then hashed.
std::uint64_t triangle_set_hash(const SurfaceMesh& m, const std::vector<std::size_t>& tris) {
  std::vector<std::array<Vec3, 3>> list;
  list.reserve(tris.size());
  for (std::size_t t : tris) {
    const auto& tri = m.triangles()[t];
    std::array<Vec3, 3> c{m.positions()[tri[0]], m.positions()[tri[1]], m.positions()[tri[2]]};
    int k = 0;
    if (lex_less3(c[1], c[k])) k = 1;
    if (lex_less3(c[2], c[k])) k = 2;
    std::rotate(c.begin(), c.begin() + k, c.end());
    list.push_back(c);
  }
  std::sort(list.begin(), list.end(), [](const auto& a, const auto& b) {
    for (int i = 0; i < 3; ++i) {
      if (lex_less3(a[i], b[i])) return true;
      if (lex_less3(b[i], a[i])) return false;
    }
    return false;
  });
  Fnv f;
  for (const auto& c : list)
    for (const Vec3& p : c) {
      f.num(p.x);
      f.num(p.y);
      f.num(p.z);
    }
  return f.h;
}
const std::uint64_t kEmptyHash = Fnv{}.h;

// The triangles `tris` of `m` as a mesh of their own, vertices in order of first use.
SurfaceMesh sub_mesh(const SurfaceMesh& m, const std::vector<std::size_t>& tris) {
  SurfaceMesh out;
  std::vector<std::uint32_t> map(m.num_vertices(), UINT32_MAX);
  for (std::size_t t : tris) {
    std::array<std::uint32_t, 3> v{};
    for (int i = 0; i < 3; ++i) {
      std::uint32_t& slot = map[m.triangles()[t][i]];
      if (slot == UINT32_MAX) slot = out.add_vertex(m.positions()[m.triangles()[t][i]]);
      v[i] = slot;
    }
    out.add_triangle(v[0], v[1], v[2]);
  }
  return out;
}

// What a block keeps of one object.
struct BlockObject {
  std::string name;
  bool failed = false;
  std::string failure;
  std::vector<std::string> warnings;
  SurfaceMesh owned, context;
  std::uint64_t owned_offset = 0;  // where `owned` starts in the block file (read later, alone)
  std::vector<std::pair<long, std::uint64_t>> owned_hashes, context_hashes;  // per slab with triangles
  double tile_seconds = 0;
};

struct BlockData {
  std::uint64_t fingerprint = 0;
  std::uint64_t index = 0;
  std::vector<BlockObject> objects;
  // The block's forest certificate: every neighbouring object pair (positions in `objects`).
  std::vector<ForestPair> pairs;
  std::string stats;  // JSON: owned_triangles and the separation's figures (separation_json)
};

// Binary block files: native little-endian numbers, strings and arrays prefixed by their length.
class Out {
 public:
  explicit Out(const fs::path& p) : f_(p, std::ios::binary | std::ios::trunc), path_(p) {
    if (!f_) throw IoError("cannot write block file " + p.string() + " (check the output folder's permissions)");
  }
  void raw(const void* p, std::size_t n) { f_.write(static_cast<const char*>(p), static_cast<std::streamsize>(n)); }
  void u64(std::uint64_t v) { raw(&v, sizeof v); }
  void i64(long v) { const std::int64_t w = v; raw(&w, sizeof w); }
  void f64(double v) { raw(&v, sizeof v); }
  void str(const std::string& s) {
    u64(s.size());
    raw(s.data(), s.size());
  }
  void mesh(const SurfaceMesh& m) {
    u64(m.num_vertices());
    raw(m.positions().data(), m.num_vertices() * sizeof(Vec3));
    u64(m.num_triangles());
    raw(m.triangles().data(), m.num_triangles() * sizeof(m.triangles()[0]));
  }
  void close() {
    f_.close();
    if (!f_) throw IoError("cannot write block file " + path_.string() + " (disk full?)");
  }

 private:
  std::ofstream f_;
  fs::path path_;
};

class In {
 public:
  explicit In(const fs::path& p) : f_(p, std::ios::binary), path_(p) {
    if (!f_) throw IoError("cannot read block file " + p.string());
  }
  void raw(void* p, std::size_t n) {
    f_.read(static_cast<char*>(p), static_cast<std::streamsize>(n));
    if (!f_) throw IoError("block file " + path_.string() + " is truncated (delete it to compute the block again)");
  }
  std::uint64_t u64() { std::uint64_t v; raw(&v, sizeof v); return v; }
  long i64() { std::int64_t v; raw(&v, sizeof v); return static_cast<long>(v); }
  double f64() { double v; raw(&v, sizeof v); return v; }
  std::string str() {
    const std::uint64_t n = count(1);
    std::string s(n, '\0');
    raw(s.data(), n);
    return s;
  }
  std::uint64_t count(std::size_t item_bytes) {
    const std::uint64_t n = u64();
    if (n > (std::uint64_t(1) << 40) / std::max<std::size_t>(item_bytes, 1))
      throw IoError("block file " + path_.string() + " is damaged (delete it to compute the block again)");
    return n;
  }
  std::uint64_t position() { return static_cast<std::uint64_t>(f_.tellg()); }
  void seek(std::uint64_t at) {
    f_.seekg(static_cast<std::streamoff>(at));
    if (!f_) throw IoError("block file " + path_.string() + " is truncated (delete it to compute the block again)");
  }
  void skip(std::uint64_t bytes) { seek(position() + bytes); }
  void skip_mesh() {
    skip(count(sizeof(Vec3)) * sizeof(Vec3));
    skip(count(12) * sizeof(SurfaceMesh::Triangle));
  }
  SurfaceMesh mesh() {
    SurfaceMesh m;
    const std::uint64_t nv = count(sizeof(Vec3));
    std::vector<Vec3> pos(nv);
    raw(pos.data(), nv * sizeof(Vec3));
    for (const Vec3& p : pos) m.add_vertex(p);
    const std::uint64_t nt = count(12);
    std::vector<SurfaceMesh::Triangle> tris(nt);
    raw(tris.data(), nt * sizeof(SurfaceMesh::Triangle));
    m.add_triangles(tris.data(), tris.data() + tris.size());  // checks the indices
    return m;
  }

 private:
  std::ifstream f_;
  fs::path path_;
};

void write_block(const BlockData& b, const fs::path& path) {
  // Written beside and renamed: a run killed while writing leaves no block that looks complete.
  const fs::path tmp = path.string() + ".part";
  {
    Out o(tmp);
    o.raw(kMagic, sizeof kMagic);
    o.u64(b.fingerprint);
    o.u64(b.index);
    o.u64(b.objects.size());
    for (const BlockObject& ob : b.objects) {
      o.str(ob.name);
      o.u64(ob.failed);
      o.str(ob.failure);
      o.u64(ob.warnings.size());
      for (const std::string& w : ob.warnings) o.str(w);
      o.f64(ob.tile_seconds);
      o.mesh(ob.owned);
      o.mesh(ob.context);
      for (const auto* hs : {&ob.owned_hashes, &ob.context_hashes}) {
        o.u64(hs->size());
        for (const auto& [s, h] : *hs) {
          o.i64(s);
          o.u64(h);
        }
      }
    }
    o.u64(b.pairs.size());
    for (const ForestPair& p : b.pairs) {
      o.u64(p.a);
      o.u64(p.b);
      o.u64(p.intersecting_pairs);
      o.f64(p.min_gap);
    }
    o.str(b.stats);
    o.close();
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw IoError("cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
}

// The header of a block file: whether it was made for this input and these options (index:
// SIZE_MAX for any block of them). Throws IoError when it is not a block file or is truncated.
bool read_header(In& in, const fs::path& path, std::uint64_t fingerprint, std::uint64_t index) {
  char magic[8];
  in.raw(magic, sizeof magic);
  if (std::memcmp(magic, kMagic, sizeof magic) != 0)
    throw IoError(path.string() + " is not an Ultramesh block file (delete it, or choose another output folder)");
  if (in.u64() != fingerprint) return false;
  const std::uint64_t stored = in.u64();
  return index == SIZE_MAX || stored == index;
}

// Reads a block file; std::nullopt when it belongs to another input or other options. Without
// `meshes` the pieces are skipped (owned_offset says where to read them from).
std::optional<BlockData> read_block(const fs::path& path, std::uint64_t fingerprint, std::uint64_t index,
                                    bool meshes = true) {
  In in(path);
  if (!read_header(in, path, fingerprint, index)) return std::nullopt;
  BlockData b;
  b.fingerprint = fingerprint;
  b.index = index;
  b.objects.resize(in.count(64));
  for (BlockObject& ob : b.objects) {
    ob.name = in.str();
    ob.failed = in.u64() != 0;
    ob.failure = in.str();
    ob.warnings.resize(in.count(8));
    for (std::string& w : ob.warnings) w = in.str();
    ob.tile_seconds = in.f64();
    ob.owned_offset = in.position();
    if (meshes) {
      ob.owned = in.mesh();
      ob.context = in.mesh();
    } else {
      in.skip_mesh();
      in.skip_mesh();
    }
    for (auto* hs : {&ob.owned_hashes, &ob.context_hashes}) {
      hs->resize(in.count(16));
      for (auto& [s, h] : *hs) {
        s = in.i64();
        h = in.u64();
      }
    }
  }
  b.pairs.resize(in.count(32));
  for (ForestPair& p : b.pairs) {
    p.a = in.u64();
    p.b = in.u64();
    p.intersecting_pairs = in.u64();
    p.min_gap = in.f64();
    if (p.a >= b.objects.size() || p.b >= b.objects.size()) throw IoError(path.string() + " is damaged (delete it)");
  }
  b.stats = in.str();
  return b;
}

// Whether the block file is there and made for this input and these options (its header only;
// index: SIZE_MAX for any); false too when it is not a block file.
bool block_is_current(const fs::path& path, std::uint64_t fingerprint, std::uint64_t index) {
  if (!fs::exists(path)) return false;
  try {
    In in(path);
    return read_header(in, path, fingerprint, index);
  } catch (const IoError&) {
    return false;
  }
}
bool block_has_fingerprint(const fs::path& path, std::uint64_t fingerprint) {
  return block_is_current(path, fingerprint, SIZE_MAX);
}

SurfaceMesh read_piece(const fs::path& path, std::uint64_t offset) {
  In in(path);
  in.seek(offset);
  return in.mesh();
}

// A block's memory, freed, goes back to the system (glibc keeps freed heap in its arenas, and
// the next block's peak would stack on it in the resident set).
void release_free_memory() {
#ifdef __GLIBC__
  malloc_trim(0);
#endif
}

fs::path block_path(const fs::path& dir, std::size_t index) {
  char name[32];
  std::snprintf(name, sizeof name, "block_%05zu.bin", index);
  return dir / name;
}

// The context slabs of a block: those above its own whose lower plane is within δ of its top
// plane (triangles of farther slabs are at least δ from the block's own).
long context_end(const std::vector<double>& planes, long end_slab, double delta) {
  const long n = static_cast<long>(planes.size());
  if (end_slab >= n) return end_slab;
  long e = end_slab + 1;
  while (e < n && planes[static_cast<std::size_t>(e)] < planes[static_cast<std::size_t>(end_slab)] + delta) ++e;
  return e;
}

std::uint64_t fingerprint_of(const Series& chosen, const ReconstructOptions& o, double forest_delta,
                             const BlockOptions& b) {
  Fnv f;
  f.str("ultramesh blocks 1");
  f.num(static_cast<std::uint64_t>(b.slabs_per_block));
  f.num(static_cast<std::uint64_t>(b.halo));
  f.num(forest_delta);
  f.num(o.separation_delta);
  f.num(o.tiler.cap_height);
  f.num(static_cast<std::uint64_t>(o.curation.has_value()));
  if (o.curation) {
    f.num(o.curation->delta);
    f.num(o.curation->simplify);
    f.num(o.curation->min_piece_area);
  }
  // The sections and contours the objects are tiled from (selected and curated).
  for (const Section& s : chosen.sections) {
    f.num(static_cast<std::uint64_t>(static_cast<std::int64_t>(s.index)));
    f.num(s.z);
    f.num(s.thickness);
    for (const Contour& c : s.contours) {
      f.str(c.name);
      f.num(static_cast<std::uint64_t>(c.points.size()));
      for (const Vec2& p : c.points) {
        f.num(p.x);
        f.num(p.y);
      }
    }
  }
  return f.h;
}

Series window_of(const Series& chosen, std::size_t first, std::size_t last) {
  Series w;
  w.name = chosen.name;
  w.units = chosen.units;
  w.source_path = chosen.source_path;
  w.format = chosen.format;
  w.z_rule = chosen.z_rule;
  w.sections.assign(chosen.sections.begin() + static_cast<long>(first), chosen.sections.begin() + static_cast<long>(last) + 1);
  return w;
}

BlockData compute_block(const Series& chosen, const std::vector<double>& planes, const BlockSpan& span,
                        const ReconstructOptions& options, double forest_delta, std::uint64_t fingerprint,
                        Progress& progress) {
  BlockData b;
  b.fingerprint = fingerprint;
  b.index = span.index;
  ReconstructOptions ro = options;
  ro.objects_regex.clear();
  ro.first_section.reset();
  ro.last_section.reset();
  ro.window.reset();
  ro.curation.reset();  // curated once for the series
  ro.certify = false;   // per object on the merged surfaces
  const Series window = window_of(chosen, span.window_first, span.window_last);
  ReconstructResult r = reconstruct(window, ro, progress);
  const long ctx_end = context_end(planes, span.end_slab, std::max(forest_delta, 0.0));
  std::size_t owned_triangles = 0;
  for (ObjectReport& o : r.objects) {
    BlockObject ob;
    ob.name = o.name;
    ob.failed = o.tiled.failed;
    ob.failure = o.tiled.failure;
    ob.warnings = o.tiled.warnings;
    ob.tile_seconds = o.tile_seconds;
    if (!ob.failed) {
      const SurfaceMesh& m = o.tiled.mesh;
      std::map<long, std::vector<std::size_t>> by_slab;
      for (std::size_t t = 0; t < m.num_triangles(); ++t) {
        const auto& tri = m.triangles()[t];
        const double cz = (m.positions()[tri[0]].z + m.positions()[tri[1]].z + m.positions()[tri[2]].z) / 3;
        const long s = std::clamp(slab_of(planes, cz), -1L, static_cast<long>(planes.size()) - 1);
        if (s >= span.first_slab && s < ctx_end) by_slab[s].push_back(t);
      }
      std::vector<std::size_t> owned, context;
      for (const auto& [s, tris] : by_slab) {
        const bool own = s < span.end_slab;
        (own ? ob.owned_hashes : ob.context_hashes).emplace_back(s, triangle_set_hash(m, tris));
        (own ? owned : context).insert((own ? owned : context).end(), tris.begin(), tris.end());
      }
      ob.owned = sub_mesh(m, owned);
      ob.context = sub_mesh(m, context);
      owned_triangles += owned.size();
    }
    o.tiled.mesh = SurfaceMesh();  // released as soon as its pieces are taken
    if (!ob.failed && ob.owned.num_triangles() == 0 && ob.context.num_triangles() == 0) continue;
    b.objects.push_back(std::move(ob));
  }
  if (forest_delta >= 0) {
    std::vector<ForestPiece> pieces;
    for (std::size_t i = 0; i < b.objects.size(); ++i) {
      if (b.objects[i].failed) continue;
      if (b.objects[i].owned.num_triangles()) pieces.push_back({&b.objects[i].owned, i, false});
      if (b.objects[i].context.num_triangles()) pieces.push_back({&b.objects[i].context, i, true});
    }
    Progress inner;
    inner.follow_cancellation_of(&progress);
    certify_forest_pieces(pieces, b.objects.size(), forest_delta, inner, &b.pairs);
  }
  // What the merge reads back: the block's size and its separation's figures.
  nlohmann::ordered_json st;
  st["owned_triangles"] = owned_triangles;
  if (r.separation) st["separation"] = nlohmann::ordered_json::parse(separation_json(*r.separation));
  b.stats = st.dump();
  return b;
}

}  // namespace

std::vector<BlockSpan> plan_blocks(const std::vector<double>& section_z, std::size_t slabs_per_block,
                                   std::size_t halo) {
  if (slabs_per_block == 0)
    throw InvalidInput("", 0, "--block-slabs must be at least 1", "e.g. --block-slabs 16");
  std::vector<BlockSpan> out;
  const long n = static_cast<long>(section_z.size());
  if (n == 0) return out;
  const long real_slabs = std::max(n - 1, 1L);
  const long per = static_cast<long>(slabs_per_block);
  for (long first = 0; first < real_slabs; first += per) {
    BlockSpan b;
    b.index = out.size();
    b.first_slab = first == 0 ? -1 : first;
    b.end_slab = first + per >= real_slabs ? n : first + per;
    const long lo = std::max(0L, first - static_cast<long>(halo));
    const long hi = std::min(n - 1, std::min(b.end_slab, n - 1) + static_cast<long>(halo));
    b.window_first = static_cast<std::size_t>(lo);
    b.window_last = static_cast<std::size_t>(hi);
    out.push_back(b);
  }
  return out;
}

BlockedReconstruction reconstruct_in_blocks(const Series& series, const ReconstructOptions& options,
                                            double forest_delta, const BlockOptions& blocks, Progress& progress) {
  BlockedReconstruction out;
  const auto t0 = std::chrono::steady_clock::now();
  if (blocks.directory.empty()) throw InvalidInput("", 0, "blocks need a folder for their files", "give -o OUTDIR");
  ReconstructResult& result = out.result;
  progress.set_total_weight((options.curation ? 0.2 : 0) + 0.1 + 1.0 + 0.2);
  Series chosen = select_and_curate(series, options, result, progress);
  if (result.curation) result.curation->series = Series();  // a copy of `chosen`: not kept twice
  // Only the points are read from here on (tiling, reproduction): the round-trip copies go.
  for (Section& sec : chosen.sections) {
    sec.images.clear();
    for (Contour& c : sec.contours) {
      std::vector<Vec2>().swap(c.stored_points);
      std::string().swap(c.comment);
    }
  }
  std::vector<double> planes;
  for (const Section& s : chosen.sections) planes.push_back(s.z);
  // Blocks must see every slab within δ above their own (the certificate's context) and a
  // section beyond it; a thinner-than-δ stack widens the halo.
  out.plan = plan_blocks(planes, blocks.slabs_per_block, blocks.halo);
  for (BlockSpan& b : out.plan) {
    const long ce = context_end(planes, b.end_slab, std::max(forest_delta, 0.0));
    const long need = std::min<long>(static_cast<long>(planes.size()) - 1, ce + 1);
    if (need > static_cast<long>(b.window_last)) b.window_last = static_cast<std::size_t>(need);
  }
  const std::uint64_t fingerprint = fingerprint_of(chosen, options, forest_delta, blocks);
  // Every object's outlines settled over the whole series (the tiler's one step that reaches
  // beyond a slab: crossing points carried from section to section), so that a block tiles its
  // slabs from the very outlines the whole series would. Contours only: memory of the input's size.
  const std::vector<std::string> names = object_names(chosen);
  std::map<std::string, std::size_t> position;
  for (std::size_t i = 0; i < names.size(); ++i) position[names[i]] = i;
  std::vector<SectionOutlines> settled(names.size());
  {
    progress.begin_stage("Settling the outlines of " + std::to_string(names.size()) + " objects", 0.1);
    Progress inner;
    inner.follow_cancellation_of(&progress);
    parallel_for(names.size(), options.threads, [&](std::size_t i) {
      settled[i] = settle_outlines(chosen, clean_outlines(chosen, names[i]), inner);
    }, progress);
    progress.throw_if_cancelled();
  }
  Series settled_series = window_of(chosen, 0, chosen.sections.empty() ? 0 : chosen.sections.size() - 1);
  for (Section& sec : settled_series.sections) sec.contours.clear();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (settled[i].failed) continue;  // reported as failed by the merge
    for (std::size_t k = 0; k < settled_series.sections.size(); ++k)
      for (auto& ring : settled[i].rings[k]) {
        Contour c;
        c.name = names[i];
        c.points = std::move(ring);
        settled_series.sections[k].contours.push_back(std::move(c));
      }
    settled[i].rings.clear();
  }

  // The manifest: what the block files belong to. Another input or other options: start afresh.
  std::error_code ec;
  fs::create_directories(blocks.directory, ec);
  if (ec) throw IoError("cannot create " + blocks.directory.string() + ": " + ec.message());
  char fp[24];
  std::snprintf(fp, sizeof fp, "%016llx", static_cast<unsigned long long>(fingerprint));
  if (blocks.ranks == 0 || blocks.rank >= blocks.ranks)
    throw InvalidInput("", 0, "rank " + std::to_string(blocks.rank) + " of " + std::to_string(blocks.ranks));
  if (blocks.rank == 0) {
    const fs::path manifest = blocks.directory / "manifest.json";
    bool same = false;
    if (fs::exists(manifest)) {
      try {
        same = nlohmann::json::parse(io::read_file(manifest)).value("fingerprint", "") == fp;
      } catch (const std::exception&) {
        same = false;
      }
    }
    // Blocks carry the fingerprint, so a stale one is never used; those of other options are
    // removed so as not to accumulate (only those: another task of an array job may already
    // have written blocks of this run, or be writing one).
    if (!same)
      for (const auto& e : fs::directory_iterator(blocks.directory))
        if (e.path().extension() == ".bin" && !block_has_fingerprint(e.path(), fingerprint)) fs::remove(e.path());
    nlohmann::ordered_json m;
    m["fingerprint"] = fp;
    m["series"] = series.source_path;
    m["sections"] = chosen.sections.size();
    m["slabs_per_block"] = blocks.slabs_per_block;
    m["halo"] = blocks.halo;
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const BlockSpan& b : out.plan)
      list.push_back({{"block", b.index}, {"file", block_path({}, b.index).string()},
                      {"slabs", {b.first_slab, b.end_slab}},
                      {"sections", {chosen.sections[b.window_first].index, chosen.sections[b.window_last].index}}});
    m["blocks"] = list;
    const fs::path part = manifest.string() + ".part";
    io::write_file(part, m.dump(2));
    fs::rename(part, manifest);  // another task reading it sees all of it or none
  }

  if (blocks.synchronize) blocks.synchronize();

  // 1. Blocks: computed (or found on disk), written, released.
  const auto tb = std::chrono::steady_clock::now();
  std::size_t first = 0, last = out.plan.empty() ? 0 : out.plan.size() - 1;
  if (blocks.only) {
    first = blocks.only->first;
    last = std::min(blocks.only->second, last);
    if (first > last || first >= out.plan.size())
      throw InvalidInput("", 0, "--blocks " + std::to_string(blocks.only->first) + ":" +
                                    std::to_string(blocks.only->second) + " is outside the plan's 0:" +
                                    std::to_string(out.plan.size() ? out.plan.size() - 1 : 0),
                         "see manifest.json for the blocks");
  }
  progress.begin_stage("Reconstructing " + std::to_string(out.plan.size()) + " blocks", 1.0);
  for (std::size_t k = first; k <= last && !out.plan.empty(); ++k) {
    progress.throw_if_cancelled();
    if (k % blocks.ranks != blocks.rank) continue;
    const fs::path p = block_path(blocks.directory, k);
    if (fs::exists(p)) {
      bool ok = false;
      try {
        ok = read_block(p, fingerprint, k).has_value();
      } catch (const IoError&) {
        ok = false;  // damaged: computed again
      }
      if (ok) {
        ++out.reused;
        progress.advance(double(k + 1 - first) / double(last + 1 - first));
        continue;
      }
    }
    Progress inner;
    inner.follow_cancellation_of(&progress);
    const BlockData b = compute_block(settled_series, planes, out.plan[k], options, forest_delta, fingerprint, inner);
    write_block(b, p);
    release_free_memory();
    ++out.computed;
    progress.advance(double(k + 1 - first) / double(last + 1 - first));
  }
  if (blocks.synchronize) blocks.synchronize();
  for (std::size_t k = 0; k < out.plan.size(); ++k)
    if (!block_is_current(block_path(blocks.directory, k), fingerprint, k)) out.missing.push_back(k);
  out.blocks_seconds = seconds_since(tb);
  if (!out.complete() || blocks.rank != 0) {
    result.wall_seconds = seconds_since(t0);
    return out;
  }

  // 2. The merge: each object's pieces in block order, welded at the planes where blocks meet.
  const auto tm = std::chrono::steady_clock::now();
  progress.begin_stage("Merging blocks", 0.2);
  std::vector<BlockData> data;
  for (std::size_t k = 0; k < out.plan.size(); ++k) {
    auto b = read_block(block_path(blocks.directory, k), fingerprint, k, /*meshes=*/false);
    if (!b) throw IoError(block_path(blocks.directory, k).string() + " belongs to another run (delete it)");
    data.push_back(std::move(*b));
  }
  // Neighbouring blocks must agree on the slabs one owns and the other kept as context.
  auto owner_of = [&](long slab) {
    for (const BlockSpan& b : out.plan)
      if (slab >= b.first_slab && slab < b.end_slab) return b.index;
    return out.plan.size() - 1;
  };
  for (std::size_t k = 0; k < data.size(); ++k) {
    std::map<std::pair<std::string, long>, std::uint64_t> mine, theirs;
    for (const BlockObject& ob : data[k].objects) {
      if (ob.failed) continue;
      for (const auto& [s, h] : ob.context_hashes) mine[{ob.name, s}] = h;
    }
    const long ctx_lo = out.plan[k].end_slab;
    const long ctx_hi = context_end(planes, ctx_lo, std::max(forest_delta, 0.0));
    std::set<std::size_t> owners;
    for (long s = ctx_lo; s < ctx_hi; ++s) owners.insert(owner_of(s));
    for (std::size_t j : owners)
      for (const BlockObject& ob : data[j].objects) {
        if (ob.failed) continue;
        for (const auto& [s, h] : ob.owned_hashes)
          if (s >= ctx_lo && s < ctx_hi) theirs[{ob.name, s}] = h;
      }
    std::set<std::pair<std::string, long>> keys;
    for (const auto& kv : mine) keys.insert(kv.first);
    for (const auto& kv : theirs) keys.insert(kv.first);
    for (const auto& key : keys) {
      const auto a = mine.find(key), b = theirs.find(key);
      const std::uint64_t ha = a == mine.end() ? kEmptyHash : a->second;
      const std::uint64_t hb = b == theirs.end() ? kEmptyHash : b->second;
      if (ha == hb) continue;
      const std::size_t s = static_cast<std::size_t>(key.second);
      out.boundary_mismatches.push_back(
          "object '" + key.first + "', slab " + std::to_string(key.second) + " (sections " +
          std::to_string(chosen.sections[s].index) + "-" +
          std::to_string(chosen.sections[std::min(s + 1, chosen.sections.size() - 1)].index) + "): blocks " +
          std::to_string(k) + " and " + std::to_string(owner_of(key.second)) +
          " made different triangles (re-run with a larger --halo)");
    }
  }

  std::vector<ObjectReport> reports(names.size());
  std::vector<std::vector<std::pair<std::size_t, const BlockObject*>>> pieces(names.size());
  for (std::size_t k = 0; k < data.size(); ++k)
    for (const BlockObject& ob : data[k].objects) pieces[position.at(ob.name)].emplace_back(k, &ob);
  const std::size_t threads = parallel_threads(names.size(), options.threads);
  auto merge_one = [&](std::size_t i) {
    ObjectReport& r = reports[i];
    r.name = names[i];
    r.tiled.warnings = settled[i].warnings;
    r.tiled.failed = settled[i].failed;
    r.tiled.failure = settled[i].failure;
    std::set<std::string> seen(r.tiled.warnings.begin(), r.tiled.warnings.end());
    for (const auto& [k, ob] : pieces[i]) {
      for (const std::string& w : ob->warnings)
        if (seen.insert(w).second) r.tiled.warnings.push_back(w);
      r.tile_seconds += ob->tile_seconds;
      if (ob->failed && !r.tiled.failed) {
        r.tiled.failed = true;
        r.tiled.failure = ob->failure;
      }
    }
    if (r.tiled.failed) return;
    SurfaceMesh& m = r.tiled.mesh;
    std::size_t previous_block = SIZE_MAX;
    std::map<std::tuple<double, double, double>, std::uint32_t> previous_plane;  // vertices on the shared plane
    for (const auto& [k, ob] : pieces[i]) {
      const SurfaceMesh p = read_piece(block_path(blocks.directory, k), ob->owned_offset);
      const double plane = out.plan[k].first_slab >= 0 ? planes[static_cast<std::size_t>(out.plan[k].first_slab)]
                                                       : -HUGE_VAL;
      const bool joins = previous_block != SIZE_MAX && previous_block + 1 == k;
      std::vector<std::uint32_t> map(p.num_vertices());
      for (std::size_t v = 0; v < p.num_vertices(); ++v) {
        const Vec3& q = p.positions()[v];
        const auto it = joins && q.z == plane ? previous_plane.find({q.x, q.y, q.z}) : previous_plane.end();
        map[v] = it != previous_plane.end() ? it->second : m.add_vertex(q);
      }
      for (const auto& t : p.triangles()) m.add_triangle(map[t[0]], map[t[1]], map[t[2]]);
      // The plane this piece shares with the next block: its top.
      previous_plane.clear();
      const long end = out.plan[k].end_slab;
      if (end < static_cast<long>(planes.size())) {
        const double top = planes[static_cast<std::size_t>(end)];
        for (std::size_t v = 0; v < p.num_vertices(); ++v)
          if (p.positions()[v].z == top) previous_plane.emplace(std::make_tuple(p.positions()[v].x, p.positions()[v].y, top), map[v]);
      }
      previous_block = k;
    }
    if (options.certify) certify_object(r, chosen, clean_outlines(chosen, r.name), progress);
    if (blocks.write_object) {
      // Written now and released: the merge holds only the objects in hand.
      blocks.write_object(names, i, r);
      r.released = r.figures();
      r.tiled.mesh = SurfaceMesh();
    }
  };
  parallel_for(names.size(), threads, merge_one, progress);
  progress.throw_if_cancelled();
  // Blocks' separation figures, summed (halos included: a slab near a boundary counts twice).
  for (const BlockData& b : data) {
    const auto st = nlohmann::json::parse(b.stats);
    out.largest_block_triangles = std::max(out.largest_block_triangles, st.value("owned_triangles", std::size_t(0)));
    if (!st.contains("separation")) continue;
    if (!result.separation) result.separation = SeparationReport{};
    SeparationReport& sp = *result.separation;
    const auto& j = st["separation"];
    sp.zone_pairs += j.value("zone_triangle_pairs", std::size_t(0));
    sp.cross_plane_pairs += j.value("cross_plane_pairs", std::size_t(0));
    sp.moves_undone += j.value("moves_undone", std::size_t(0));
    sp.vertices_lowered += j.value("vertices_lowered", std::size_t(0));
    sp.vertices_raised += j.value("vertices_raised", std::size_t(0));
    sp.edges_split += j.value("edges_split", std::size_t(0));
    sp.held_triangles += j.value("held_triangles", std::size_t(0));
    sp.thin_slabs += j.value("thin_slabs", std::size_t(0));
    sp.largest_move = std::max(sp.largest_move, j.value("largest_move", 0.0));
    sp.seconds += j.value("seconds", 0.0);
    for (const auto& w : j.value("warnings", std::vector<std::string>{}))
      if (std::find(sp.warnings.begin(), sp.warnings.end(), w) == sp.warnings.end()) sp.warnings.push_back(w);
  }
  for (ObjectReport& r : reports) {
    result.tile_seconds += r.tile_seconds;
    result.certify_seconds += r.certify_seconds;
    result.objects.push_back(std::move(r));
  }
  result.threads = threads;
  out.merge_seconds = seconds_since(tm);

  // 3. The forest certificate from the blocks' own: object pairs by name, failed objects left out.
  if (forest_delta >= 0) {
    const auto tf = std::chrono::steady_clock::now();
    ReconstructedForest forest;
    std::map<std::string, std::size_t> index;
    for (const ObjectReport& r : result.objects)
      if (!r.tiled.failed) {
        index[r.name] = forest.names.size();
        forest.names.push_back(r.name);
      }
    // A pair seen by several blocks: intersections summed (each triangle pair is in one block
    // only), the gap at its minimum.
    std::map<std::pair<std::size_t, std::size_t>, ForestPair> pairs;
    for (const BlockData& b : data)
      for (const ForestPair& p : b.pairs) {
        const auto ia = index.find(b.objects[p.a].name), ib = index.find(b.objects[p.b].name);
        if (ia == index.end() || ib == index.end()) continue;
        const auto key = std::make_pair(std::min(ia->second, ib->second), std::max(ia->second, ib->second));
        auto [it, fresh] = pairs.emplace(key, ForestPair{key.first, key.second, 0, p.min_gap});
        it->second.intersecting_pairs += p.intersecting_pairs;
        if (!fresh) it->second.min_gap = std::min(it->second.min_gap, p.min_gap);
      }
    std::vector<ForestPair> list;
    for (const auto& [key, p] : pairs) list.push_back(p);
    forest.certificate = certificate_from_pairs(list, forest.names.size(), forest_delta);
    out.forest = std::move(forest);
    out.forest_seconds = seconds_since(tf);
  }
  result.wall_seconds = seconds_since(t0);
  out.merged = true;
  return out;
}

std::string blocks_json(const BlockedReconstruction& b, const BlockOptions& options) {
  nlohmann::ordered_json j;
  j["blocks"] = b.plan.size();
  j["slabs_per_block"] = options.slabs_per_block;
  j["halo"] = options.halo;
  j["ranks"] = options.ranks;
  j["computed"] = b.computed;
  j["reused"] = b.reused;
  j["missing"] = b.missing;
  j["boundary_mismatches"] = b.boundary_mismatches;
  j["largest_block_triangles"] = b.largest_block_triangles;
  j["seconds"] = {{"blocks", b.blocks_seconds}, {"merge_and_certify", b.merge_seconds},
                  {"forest_certificate", b.forest_seconds}};
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string with_blocks(const std::string& report, const std::string& blocks) {
  auto j = nlohmann::ordered_json::parse(report);
  j["blocks"] = nlohmann::ordered_json::parse(blocks);
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace um::ops
