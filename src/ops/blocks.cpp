#include "ops/blocks.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <map>
#include <set>
#include <tuple>
#include <mutex>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "core/errors.h"
#include "core/parallel.h"
#include "io/text_scan.h"
#include "algo/curation.h"
#include "algo/predicates.h"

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

std::uint64_t fingerprint_of(const Series& meta, const std::vector<std::uint64_t>& section_hashes,
                             const ReconstructOptions& o, double forest_delta, const BlockOptions& b) {
  Fnv f;
  f.str("ultramesh blocks 2");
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
  for (std::size_t k = 0; k < meta.sections.size(); ++k) {
    const Section& s = meta.sections[k];
    f.num(static_cast<std::uint64_t>(static_cast<std::int64_t>(s.index)));
    f.num(s.z);
    f.num(s.thickness);
    f.num(section_hashes[k]);
  }
  return f.h;
}

// What a block's or an object's series keeps of the input's: its name, units, source and z rule.
Series header_of(const Series& s) {
  Series h;
  h.name = s.name;
  h.units = s.units;
  h.source_path = s.source_path;
  h.format = s.format;
  h.z_rule = s.z_rule;
  return h;
}

Series window_of(const Series& chosen, std::size_t first, std::size_t last) {
  Series w = header_of(chosen);
  w.sections.assign(chosen.sections.begin() + static_cast<long>(first), chosen.sections.begin() + static_cast<long>(last) + 1);
  return w;
}

// `window`: the block's sections (span.window_first..window_last) with the settled outlines.
BlockData compute_block(const Series& window, const std::vector<double>& planes, const BlockSpan& span,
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


using Ring = std::vector<Vec2>;

// Contours written to a file as they are made and read back by seeking (pread: from any
// thread), so that the run holds a few sections or one object at a time, not the series. The
// file is removed with the spool.
// A spool's rings with the source line of each (0 for rings curation made or the tiler settled).
struct SpooledRings {
  std::vector<Ring> rings;
  std::vector<int> lines;
};

class Spool {
 public:
  // A new spool (written here), or another process's (read only). `remove`: the file goes with
  // the spool (another rank may still read it otherwise: see reconstruct_in_blocks).
  Spool(fs::path path, bool write, bool remove) : path_(std::move(path)), remove_(remove) {
    fd_ = write ? ::open(path_.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644)
                : ::open(path_.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0)
      throw IoError(std::string(write ? "cannot create " : "cannot open ") + path_.string() + ": " + std::strerror(errno));
    if (!write) {
      struct stat st {};
      if (::fstat(fd_, &st) == 0) size_ = static_cast<std::uint64_t>(st.st_size);
    }
  }
  ~Spool() {
    ::close(fd_);
    std::error_code ec;
    if (remove_) fs::remove(path_, ec);
  }
  Spool(const Spool&) = delete;
  Spool& operator=(const Spool&) = delete;

  // Record: u64 length of what follows, u32 rings, per ring i32 source line, u32 points and
  // (x, y) doubles. `lines`: one per ring, or empty (all 0).
  std::uint64_t append(const std::vector<Ring>& rings, const std::vector<int>& lines = {}) {
    std::string buf(8, '\0');
    auto put = [&](const void* p, std::size_t n) { buf.append(static_cast<const char*>(p), n); };
    const auto count = static_cast<std::uint32_t>(rings.size());
    put(&count, 4);
    for (std::size_t k = 0; k < rings.size(); ++k) {
      const Ring& r = rings[k];
      const std::int32_t line = k < lines.size() ? lines[k] : 0;
      put(&line, 4);
      const auto n = static_cast<std::uint32_t>(r.size());
      put(&n, 4);
      for (const Vec2& q : r) {
        put(&q.x, 8);
        put(&q.y, 8);
      }
    }
    const std::uint64_t length = buf.size() - 8;
    std::memcpy(buf.data(), &length, 8);
    std::lock_guard<std::mutex> lock(mutex_);
    const std::uint64_t at = size_;
    for (std::size_t done = 0; done < buf.size();) {
      const ssize_t w = ::pwrite(fd_, buf.data() + done, buf.size() - done, static_cast<off_t>(at + done));
      if (w <= 0) throw IoError("cannot write " + path_.string() + ": " + std::strerror(errno));
      done += static_cast<std::size_t>(w);
    }
    size_ += buf.size();
    bytes_ = std::max(bytes_, size_);
    return at;
  }

  SpooledRings read(std::uint64_t at) const {
    std::uint64_t length = 0;
    read_exactly(&length, 8, at);
    if (at + 8 > size_ || length > size_ - at - 8)
      throw IoError(path_.string() + ": damaged record at " + std::to_string(at) + " (longer than the file)");
    std::string buf(length, '\0');
    read_exactly(buf.data(), length, at + 8);
    std::size_t pos = 0;
    auto get = [&](void* p, std::size_t n) {
      if (pos + n > buf.size()) throw IoError(path_.string() + ": damaged record at " + std::to_string(at));
      std::memcpy(p, buf.data() + pos, n);
      pos += n;
    };
    std::uint32_t count = 0;
    get(&count, 4);
    if (count > length / 8) throw IoError(path_.string() + ": damaged record at " + std::to_string(at));
    SpooledRings out;
    out.rings.resize(count);
    out.lines.resize(count);
    for (std::uint32_t k = 0; k < count; ++k) {
      Ring& r = out.rings[k];
      std::int32_t line = 0;
      get(&line, 4);
      out.lines[k] = line;
      std::uint32_t n = 0;
      get(&n, 4);
      if (n > length / 16) throw IoError(path_.string() + ": damaged record at " + std::to_string(at));
      r.resize(n);
      for (Vec2& q : r) {
        get(&q.x, 8);
        get(&q.y, 8);
      }
    }
    return out;
  }
  std::uint64_t bytes() const { return bytes_; }
  // On disk for another node to read (a shared file system need not show it otherwise).
  void sync() const {
    if (::fdatasync(fd_) != 0) throw IoError("cannot write " + path_.string() + ": " + std::strerror(errno));
  }
  const fs::path& path() const { return path_; }

 private:
  void read_exactly(void* p, std::size_t n, std::uint64_t at) const {
    for (std::size_t done = 0; done < n;) {
      const ssize_t r = ::pread(fd_, static_cast<char*>(p) + done, n - done, static_cast<off_t>(at + done));
      if (r <= 0) throw IoError("cannot read " + path_.string() + (r < 0 ? ": " + std::string(std::strerror(errno)) : ": truncated"));
      done += static_cast<std::size_t>(r);
    }
  }
  fs::path path_;
  bool remove_ = true;
  int fd_ = -1;
  std::mutex mutex_;
  std::uint64_t size_ = 0, bytes_ = 0;
};

// Where one object's rings on one section are: section (position in `meta`), spool (the rank that
// wrote it), offset.
struct SpoolEntry {
  std::size_t section = 0, spool = 0;
  std::uint64_t offset = 0;
};
using SpoolIndex = std::vector<SpoolEntry>;  // of one object, by section
using Spools = std::vector<std::unique_ptr<Spool>>;  // by rank

// The sections of `meta` (metadata only) holding the rings of `objects` (their names and spool
// indexes) that fall in sections first..last, object by object in the given order.
Series window_from_spool(const Series& meta, std::size_t first, std::size_t last, const Spools& spools,
                         const std::vector<std::string>& names, const std::vector<SpoolIndex>& index,
                         const std::vector<std::size_t>& objects) {
  Series w = window_of(meta, first, last);
  for (std::size_t i : objects) {
    auto it = std::lower_bound(index[i].begin(), index[i].end(), first,
                               [](const SpoolEntry& e, std::size_t k) { return e.section < k; });
    for (; it != index[i].end() && it->section <= last; ++it) {
      SpooledRings got = spools[it->spool]->read(it->offset);
      for (std::size_t k = 0; k < got.rings.size(); ++k) {
        Contour c;
        c.name = names[i];
        c.points = std::move(got.rings[k]);
        c.source_line = got.lines[k];
        w.sections[it->section - first].contours.push_back(std::move(c));
      }
    }
  }
  return w;
}


// Ranks of one MPI run share their spools through the blocks folder: what each curated and
// settled is listed in a JSON file beside its spool. Doubles round-trip exactly (17 digits);
// the non-finite ones are written as strings.
nlohmann::json json_number(double v) {
  if (std::isfinite(v)) return v;
  return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
}
double number_of(const nlohmann::json& j) {
  if (j.is_number()) return j.get<double>();
  const std::string t = j.get<std::string>();
  return t == "inf" ? HUGE_VAL : t == "-inf" ? -HUGE_VAL : NAN;
}

// A section file's metadata, as a rank that parsed it hands it to the others.
nlohmann::json section_metadata_json(const SectionMetadata& m) {
  nlohmann::json skipped = nlohmann::json::array();
  for (const SkippedItem& k : m.skipped) skipped.push_back({k.file, k.line, k.item, k.reason});
  return {{"item", m.item},
          {"is_section", m.is_section},
          {"index", m.section.index},
          {"z", json_number(m.section.z)},
          {"thickness", json_number(m.section.thickness)},
          {"align_locked", m.section.align_locked},
          {"source_file", m.section.source_file},
          {"skipped", std::move(skipped)},
          {"warnings", m.warnings}};
}
SectionMetadata section_metadata_from_json(const nlohmann::json& j) {
  SectionMetadata m;
  m.item = j.at("item");
  m.is_section = j.at("is_section");
  m.section.index = j.at("index");
  m.section.z = number_of(j.at("z"));
  m.section.thickness = number_of(j.at("thickness"));
  m.section.align_locked = j.at("align_locked");
  m.section.source_file = j.at("source_file");
  for (const auto& k : j.at("skipped")) m.skipped.push_back({k.at(0), k.at(1), k.at(2), k.at(3)});
  m.warnings = j.at("warnings").get<std::vector<std::string>>();
  return m;
}

nlohmann::json curation_part_json(const CurationResult& c) {
  nlohmann::json j;
  j["counts"] = {c.close_pairs, c.overlapping_pairs, c.nested_pairs, c.clusters, c.sections_changed};
  j["area_removed"] = json_number(c.area_removed);
  j["min_gap_after"] = json_number(c.min_gap_after);
  j["warnings"] = c.warnings;
  j["outline_warning_objects"] = c.outline_warning_objects;
  nlohmann::json changes = nlohmann::json::array();
  for (const CurationChange& x : c.changes)
    changes.push_back({x.section, x.object, x.lines, json_number(x.area_before), json_number(x.area_after),
                       x.contours_before, x.contours_after, json_number(x.min_gap_before), x.neighbours, x.what});
  j["changes"] = changes;
  nlohmann::json remaining = nlohmann::json::array();
  for (const CloseContourPair& x : c.remaining)
    remaining.push_back({x.section, x.a, x.b, json_number(x.distance), x.overlap});
  j["remaining"] = remaining;
  return j;
}

CurationResult curation_part_from_json(const nlohmann::json& j) {
  CurationResult c;
  const auto& n = j.at("counts");
  c.close_pairs = n.at(0);
  c.overlapping_pairs = n.at(1);
  c.nested_pairs = n.at(2);
  c.clusters = n.at(3);
  c.sections_changed = n.at(4);
  c.area_removed = number_of(j.at("area_removed"));
  c.min_gap_after = number_of(j.at("min_gap_after"));
  c.warnings = j.at("warnings").get<std::vector<std::string>>();
  c.outline_warning_objects = j.at("outline_warning_objects").get<std::vector<std::string>>();
  for (const auto& x : j.at("changes")) {
    CurationChange ch;
    ch.section = x.at(0);
    ch.object = x.at(1);
    ch.lines = x.at(2).get<std::vector<int>>();
    ch.area_before = number_of(x.at(3));
    ch.area_after = number_of(x.at(4));
    ch.contours_before = x.at(5);
    ch.contours_after = x.at(6);
    ch.min_gap_before = number_of(x.at(7));
    ch.neighbours = x.at(8).get<std::vector<std::string>>();
    ch.what = x.at(9);
    c.changes.push_back(std::move(ch));
  }
  for (const auto& x : j.at("remaining")) {
    CloseContourPair p;
    p.section = x.at(0);
    p.a = x.at(1);
    p.b = x.at(2);
    p.distance = number_of(x.at(3));
    p.overlap = x.at(4);
    c.remaining.push_back(std::move(p));
  }
  return c;
}


// What a rank that merged some objects hands rank 0: each object's report without its mesh.
nlohmann::json object_report_json(const ObjectReport& r) {
  const MeshFigures f = r.figures();
  const MeshCertificate& c = r.certificate;
  const ContourReproduction& p = r.reproduction;
  const MeshQuality& q = r.quality;
  nlohmann::json j;
  j["name"] = r.name;
  j["tiled"] = {r.tiled.failed, r.tiled.failure, r.tiled.warnings};
  j["figures"] = {f.triangles, f.vertices, json_number(f.area), json_number(f.volume)};
  j["certificate"] = {c.closed, c.manifold, c.oriented_outward, c.self_intersection_free, c.triangles, c.vertices,
                      c.boundary_edges, c.non_manifold_edges, c.non_manifold_vertices, c.inconsistent_edges,
                      c.degenerate_triangles, c.self_intersecting_pairs, c.components, c.isolated_vertices, c.genus,
                      json_number(c.area), json_number(c.volume), json_number(c.min_angle_deg),
                      json_number(c.max_angle_deg), c.intersecting_pairs, c.problems};
  j["reproduction"] = {p.sections_checked, json_number(p.max_deviation), p.worst_section, json_number(p.tolerance),
                       p.in_plane_triangles, p.problems};
  nlohmann::json fr = nlohmann::json::array();
  for (double x : q.fraction_ratio_at_most) fr.push_back(json_number(x));
  j["quality"] = {q.triangles, q.degenerate, json_number(q.min_angle_deg), json_number(q.mean_min_angle_deg),
                  json_number(q.max_angle_deg), json_number(q.mean_max_angle_deg), json_number(q.q_min),
                  json_number(q.q_mean), json_number(q.ratio_max), json_number(q.ratio_mean),
                  json_number(q.ratio_median), fr};
  j["seconds"] = {json_number(r.tile_seconds), json_number(r.certify_seconds)};
  return j;
}

ObjectReport object_report_from_json(const nlohmann::json& j) {
  ObjectReport r;
  r.name = j.at("name");
  const auto& t = j.at("tiled");
  r.tiled.name = r.name;
  r.tiled.failed = t.at(0);
  r.tiled.failure = t.at(1);
  r.tiled.warnings = t.at(2).get<std::vector<std::string>>();
  const auto& f = j.at("figures");
  if (!r.tiled.failed)
    r.released = MeshFigures{f.at(0).get<std::size_t>(), f.at(1).get<std::size_t>(), number_of(f.at(2)),
                             number_of(f.at(3))};
  const auto& c = j.at("certificate");
  MeshCertificate& m = r.certificate;
  m.closed = c.at(0);
  m.manifold = c.at(1);
  m.oriented_outward = c.at(2);
  m.self_intersection_free = c.at(3);
  m.triangles = c.at(4);
  m.vertices = c.at(5);
  m.boundary_edges = c.at(6);
  m.non_manifold_edges = c.at(7);
  m.non_manifold_vertices = c.at(8);
  m.inconsistent_edges = c.at(9);
  m.degenerate_triangles = c.at(10);
  m.self_intersecting_pairs = c.at(11);
  m.components = c.at(12);
  m.isolated_vertices = c.at(13);
  m.genus = c.at(14);
  m.area = number_of(c.at(15));
  m.volume = number_of(c.at(16));
  m.min_angle_deg = number_of(c.at(17));
  m.max_angle_deg = number_of(c.at(18));
  m.intersecting_pairs = c.at(19).get<std::vector<std::pair<std::uint32_t, std::uint32_t>>>();
  m.problems = c.at(20).get<std::vector<std::string>>();
  const auto& p = j.at("reproduction");
  r.reproduction.sections_checked = p.at(0);
  r.reproduction.max_deviation = number_of(p.at(1));
  r.reproduction.worst_section = p.at(2);
  r.reproduction.tolerance = number_of(p.at(3));
  r.reproduction.in_plane_triangles = p.at(4);
  r.reproduction.problems = p.at(5).get<std::vector<std::string>>();
  const auto& q = j.at("quality");
  MeshQuality& mq = r.quality;
  mq.triangles = q.at(0);
  mq.degenerate = q.at(1);
  mq.min_angle_deg = number_of(q.at(2));
  mq.mean_min_angle_deg = number_of(q.at(3));
  mq.max_angle_deg = number_of(q.at(4));
  mq.mean_max_angle_deg = number_of(q.at(5));
  mq.q_min = number_of(q.at(6));
  mq.q_mean = number_of(q.at(7));
  mq.ratio_max = number_of(q.at(8));
  mq.ratio_mean = number_of(q.at(9));
  mq.ratio_median = number_of(q.at(10));
  for (std::size_t k = 0; k < mq.fraction_ratio_at_most.size(); ++k)
    mq.fraction_ratio_at_most[k] = number_of(q.at(11).at(k));
  r.tile_seconds = number_of(j.at("seconds").at(0));
  r.certify_seconds = number_of(j.at("seconds").at(1));
  return r;
}

// Written beside and renamed: a rank reading it after the barrier sees all of it.
void write_json_file(const fs::path& path, const nlohmann::json& j) {
  const fs::path part = path.string() + ".part";
  io::write_file(part, j.dump());
  fs::rename(part, path);
}
nlohmann::json read_json_file(const fs::path& path) {
  try {
    return nlohmann::json::parse(io::read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw IoError(path.string() + ": " + e.what() + " (written by another rank of this run: is the folder shared?)");
  }
}

std::string host_name() {
  char host[256] = {};
  if (::gethostname(host, sizeof host - 1) != 0 || !host[0]) return "host";
  return host;
}

// This process's spool names: "spool-PID-rR-of-N@HOST" (see remove_stale_spools).
std::string own_spool_stem(std::size_t rank, std::size_t ranks) {
  return "spool-" + std::to_string(::getpid()) + "-r" + std::to_string(rank) + "-of-" + std::to_string(ranks) + "@" +
         host_name();
}

// Spools a killed run left behind (its process on this host is gone): removed. Another host's,
// or a live process's, are left alone.
void remove_stale_spools(const fs::path& dir) {
  const std::string host = host_name();
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (n.rfind("spool-", 0) != 0) continue;
    const auto at = n.find('@'), dot = n.rfind('.');
    if (at == std::string::npos || dot == std::string::npos || dot < at) continue;
    if (n.substr(at + 1, dot - at - 1) != host) continue;
    long long pid = 0;
    if (!io::parse_int(n.substr(6, n.find('-', 6) - 6), pid) || pid <= 0) continue;
    if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) fs::remove(e.path(), ec);
  }
}

// Files removed when the run ends (rank 0's: the other ranks' spools, read by its merge).
struct RemovedAtEnd {
  std::vector<fs::path> paths;
  ~RemovedAtEnd() {
    std::error_code ec;
    for (const fs::path& p : paths) fs::remove(p, ec);
  }
};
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
  return reconstruct_in_blocks(
      [&](const SectionVisitor& visit, Progress& p, const SharedReading* shared) {
        return stream_series(series, visit, options.threads, p, shared);
      },
      options, forest_delta, blocks, progress);
}

BlockedReconstruction reconstruct_in_blocks(const SectionReader& read, const ReconstructOptions& options,
                                            double forest_delta, const BlockOptions& blocks, Progress& progress) {
  BlockedReconstruction out;
  const auto t0 = std::chrono::steady_clock::now();
  if (blocks.directory.empty()) throw InvalidInput("", 0, "blocks need a folder for their files", "give -o OUTDIR");
  if (blocks.ranks == 0 || blocks.rank >= blocks.ranks)
    throw InvalidInput("", 0, "rank " + std::to_string(blocks.rank) + " of " + std::to_string(blocks.ranks));
  ReconstructResult& result = out.result;
  progress.set_total_weight((options.window ? 1.0 : 0) + 1.0 + 0.1 + 1.0 + 0.2);
  std::error_code ec;
  fs::create_directories(blocks.directory, ec);
  if (ec) throw IoError("cannot create " + blocks.directory.string() + ": " + ec.message());

  // 1. The sections, read one at a time: selected, curated (curation is per section), their
  // contours spooled by object, released. Only the index of the spool stays.
  const auto wanted = object_filter(options);
  auto in_range = [&](int index) {
    return !(options.first_section && index < *options.first_section) &&
           !(options.last_section && index > *options.last_section);
  };
  // An object is chosen whole when one of its contours meets the window: found in a first pass.
  std::optional<std::set<std::string>> meeting_window;
  if (options.window) {
    std::mutex mutex;
    std::map<std::size_t, std::set<std::string>> by_item;  // the reader may drop an item later
    progress.begin_stage("Finding the objects that meet the window", 1.0);
    StageProgress reading(progress);
    const StreamedSeries first = read([&](std::size_t item, Section&& sec) {
      if (!in_range(sec.index)) return;
      std::set<std::string> here;
      for (const Contour& c : sec.contours)
        if (c.closed && wanted(c.name) && ring_meets_box(c.points, *options.window)) here.insert(c.name);
      std::lock_guard<std::mutex> lock(mutex);
      by_item[item] = std::move(here);
    }, reading, nullptr);
    meeting_window.emplace();
    for (std::size_t item : first.item_of)
      if (const auto it = by_item.find(item); it != by_item.end())
        meeting_window->insert(it->second.begin(), it->second.end());
  }
  // Per section item: its objects' records in the spool (first appearance order), its hash,
  // the objects it had before curation, and curation's figures.
  struct SectionEntry {
    std::vector<std::pair<std::string, std::uint64_t>> objects;
    std::vector<std::string> before, after;  // objects with a contour of 3 points or more
    std::uint64_t hash = 0;
    std::optional<CurationResult> curation;
    std::size_t spool = 0;  // the rank that curated it
  };
  // MPI ranks share the work: rank r curates the section items i with i % ranks == r and settles
  // the objects i with i % ranks == r, and every rank reads the others' spools (array tasks,
  // which cannot wait for each other, each do all of it).
  const bool shared = blocks.synchronize && blocks.ranks > 1;
  // The JSON files ranks exchange are named by rank; the spools also by process, so that two
  // runs on one folder (two --blocks batches at once) never share one.
  auto spool_path = [&](std::size_t r, const std::string& what) {
    return blocks.directory / ("spool-" + std::to_string(r) + "-of-" + std::to_string(blocks.ranks) + "." + what);
  };
  remove_stale_spools(blocks.directory);
  const std::string spool_stem = own_spool_stem(blocks.rank, blocks.ranks);
  // Rank 0 merges last and removes every rank's spools; the others leave theirs to it.
  const bool remove_own = !shared || blocks.rank == 0;
  RemovedAtEnd index_files;
  // Hands what this rank did to the others: its list (and its spool, synced first) in
  // spool-R-of-N.WHAT.json, then a barrier; then, on every rank (or rank 0 alone), calls
  // take(r, list, spool file) for each other rank r. Rank 0 removes the files at the end.
  auto exchange = [&](const std::string& what, const Spool* own, nlohmann::json list, bool only_rank_0_takes,
                      const std::function<void(std::size_t, const nlohmann::json&, const fs::path&)>& take) {
    if (own) own->sync();
    write_json_file(spool_path(blocks.rank, what + ".json"),
                    {{"spool", own ? own->path().filename().string() : std::string()}, {"list", std::move(list)}});
    blocks.synchronize();
    if (blocks.rank == 0)
      for (std::size_t r = 0; r < blocks.ranks; ++r) index_files.paths.push_back(spool_path(r, what + ".json"));
    if (only_rank_0_takes && blocks.rank != 0) return;
    for (std::size_t r = 0; r < blocks.ranks; ++r) {
      if (r == blocks.rank) continue;
      const nlohmann::json index = read_json_file(spool_path(r, what + ".json"));
      take(r, index.at("list"), blocks.directory / index.at("spool").get<std::string>());
    }
  };
  Spools curated(blocks.ranks);
  curated[blocks.rank] = std::make_unique<Spool>(blocks.directory / (spool_stem + ".curated"), true, remove_own);
  Spool& my_curated = *curated[blocks.rank];
  std::mutex entries_mutex;
  std::map<std::size_t, SectionEntry> entries;
  const auto tr = std::chrono::steady_clock::now();
  progress.begin_stage(options.curation ? "Reading and curating sections" : "Reading sections", 1.0);
  StageProgress reading(progress);
  // Ranks parse only their own section files and tell each other what the files held (index,
  // thickness, skipped items), so that every rank orders the sections and sets z as one would.
  SharedReading sharing;
  if (shared) {
    sharing.parses = [&](std::size_t item) { return item % blocks.ranks == blocks.rank; };
    sharing.exchange = [&](std::vector<SectionMetadata>&& own) {
      nlohmann::json list = nlohmann::json::array();
      for (const SectionMetadata& m : own) list.push_back(section_metadata_json(m));
      std::vector<SectionMetadata> all = std::move(own);
      exchange("sections", nullptr, std::move(list), false, [&](std::size_t, const nlohmann::json& items, const fs::path&) {
        for (const auto& j : items) all.push_back(section_metadata_from_json(j));
      });
      return all;
    };
  }
  StreamedSeries streamed = read([&](std::size_t item, Section&& sec) {
    progress.throw_if_cancelled();
    if (!in_range(sec.index) || SharedReading::leaves(shared ? &sharing : nullptr, item)) return;
    SectionEntry e;
    e.spool = blocks.rank;
    auto add_once = [](std::vector<std::string>& list, const Contour& c) {  // objects of 3+ point contours
      if (c.points.size() >= 3 && std::find(list.begin(), list.end(), c.name) == list.end()) list.push_back(c.name);
    };
    std::vector<Contour> kept;
    for (Contour& c : sec.contours) {
      if (!c.closed || !wanted(c.name) || (meeting_window && !meeting_window->count(c.name)))
        continue;
      add_once(e.before, c);
      kept.push_back(std::move(c));
    }
    sec.contours = std::move(kept);
    sec.images.clear();
    if (options.curation) {
      Series one;
      one.name = "section";
      one.source_path = sec.source_file;  // named by curation's errors
      one.sections.push_back(std::move(sec));
      CurationOptions co = *options.curation;
      co.threads = 1;  // sections are read and curated side by side
      NullProgress quiet;
      quiet.follow_cancellation_of(&progress);
      e.curation = curate_sections(one, co, quiet);
      sec = std::move(e.curation->series.sections.front());
      e.curation->series = Series();
    }
    // The contours grouped by object, in order of first appearance (the tiler reads an object's
    // contours in their order; the objects' order is that of first appearance either way).
    struct Group {
      std::string name;
      std::vector<Ring> rings;
      std::vector<int> lines;
    };
    std::vector<Group> groups;
    for (Contour& c : sec.contours) {
      auto it = std::find_if(groups.begin(), groups.end(), [&](const Group& g) { return g.name == c.name; });
      if (it == groups.end()) it = groups.insert(groups.end(), Group{c.name, {}, {}});
      add_once(e.after, c);
      it->rings.push_back(std::move(c.points));
      it->lines.push_back(c.source_line);
    }
    Fnv f;
    for (const auto& [name, rings, lines] : groups) {
      f.str(name);
      for (const Ring& r : rings) {
        f.num(static_cast<std::uint64_t>(r.size()));
        for (const Vec2& q : r) {
          f.num(q.x);
          f.num(q.y);
        }
      }
      e.objects.emplace_back(name, my_curated.append(rings, lines));
    }
    e.hash = f.h;
    std::lock_guard<std::mutex> lock(entries_mutex);
    entries[item] = std::move(e);
  }, reading, shared ? &sharing : nullptr);
  progress.throw_if_cancelled();
  if (shared) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& [item, e] : entries) {
      nlohmann::json j;
      j["item"] = item;
      j["hash"] = e.hash;
      j["objects"] = e.objects;
      j["before"] = e.before;
      j["after"] = e.after;
      if (e.curation) j["curation"] = curation_part_json(*e.curation);
      list.push_back(std::move(j));
    }
    exchange("curated", &my_curated, std::move(list), false,
             [&](std::size_t r, const nlohmann::json& sections, const fs::path& spool) {
               curated[r] = std::make_unique<Spool>(spool, false, blocks.rank == 0);
               for (const auto& j : sections) {
                 SectionEntry e;
                 e.spool = r;
                 e.hash = j.at("hash");
                 e.objects = j.at("objects").get<std::vector<std::pair<std::string, std::uint64_t>>>();
                 e.before = j.at("before").get<std::vector<std::string>>();
                 e.after = j.at("after").get<std::vector<std::string>>();
                 if (j.contains("curation")) e.curation = curation_part_from_json(j["curation"]);
                 entries[j.at("item").get<std::size_t>()] = std::move(e);
               }
             });
  }
  const double read_seconds = seconds_since(tr);

  // The chosen sections (metadata only: the contours are in the spool) and the objects.
  Series meta = header_of(streamed.header);
  std::vector<std::uint64_t> section_hashes;
  std::vector<std::string> names;
  std::map<std::string, std::size_t> position;
  std::vector<SpoolIndex> curated_of;
  std::vector<std::string> before_names;
  std::set<std::string> before_set, after_set;
  std::vector<std::pair<std::string, std::string>> outline_warnings;  // (object, warning)
  std::vector<std::string> section_warnings;
  std::optional<CurationResult> curation;
  if (options.curation) {
    curation.emplace();
    curation->delta = options.curation->delta;
    curation->min_gap_after = HUGE_VAL;
  }
  for (std::size_t k = 0; k < streamed.header.sections.size(); ++k) {
    const Section& h = streamed.header.sections[k];
    if (!in_range(h.index)) continue;
    Section m;
    m.index = h.index;
    m.z = h.z;
    m.thickness = h.thickness;
    m.source_file = h.source_file;
    const std::size_t at = meta.sections.size();
    meta.sections.push_back(std::move(m));
    const auto it = entries.find(streamed.item_of[k]);
    if (it == entries.end()) {
      section_hashes.push_back(0);
      continue;
    }
    SectionEntry& e = it->second;
    section_hashes.push_back(e.hash);
    for (auto& [name, offset] : e.objects) {
      auto [p, fresh] = position.emplace(name, names.size());
      if (fresh) {
        names.push_back(name);
        curated_of.emplace_back();
      }
      curated_of[p->second].push_back({at, e.spool, offset});
    }
    after_set.insert(e.after.begin(), e.after.end());
    for (const std::string& n : e.before)
      if (before_set.insert(n).second) before_names.push_back(n);
    if (e.curation && curation) {
      CurationResult& c = *e.curation;
      curation->close_pairs += c.close_pairs;
      curation->overlapping_pairs += c.overlapping_pairs;
      curation->nested_pairs += c.nested_pairs;
      curation->clusters += c.clusters;
      curation->sections_changed += c.sections_changed;
      curation->area_removed += c.area_removed;
      curation->min_gap_after = std::min(curation->min_gap_after, c.min_gap_after);
      for (auto& x : c.changes) curation->changes.push_back(std::move(x));
      // curate()'s order: the outlines' warnings object by object, then the sections' in order.
      const std::size_t nw = std::min(c.outline_warning_objects.size(), c.warnings.size());
      for (std::size_t k = 0; k < nw; ++k)
        outline_warnings.push_back({c.outline_warning_objects[k], std::move(c.warnings[k])});
      for (std::size_t k = nw; k < c.warnings.size(); ++k) section_warnings.push_back(std::move(c.warnings[k]));
      for (auto& x : c.remaining) curation->remaining.push_back(std::move(x));
    }
  }
  entries.clear();
  if (curation) {
    std::stable_sort(outline_warnings.begin(), outline_warnings.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    for (auto& [object, w] : outline_warnings) {
      curation->outline_warning_objects.push_back(object);
      curation->warnings.push_back(std::move(w));
    }
    for (auto& w : section_warnings) curation->warnings.push_back(std::move(w));
    std::sort(before_names.begin(), before_names.end());
    for (const std::string& n : before_names)
      if (!after_set.count(n)) {
        curation->objects_removed.push_back(n);
        curation->warnings.push_back(removed_object_warning(n));
      }
    curation->seconds = read_seconds;  // read and curated together
    result.curation = std::move(curation);
    result.curate_seconds = read_seconds;
  } else {
    result.select_seconds = read_seconds;
  }
  result.sections_used = meta.sections.size();
  out.series = std::move(streamed.header);
  for (Section& sec : out.series.sections) sec.images.clear();

  // An object's curated contours as a series of its own (the sections' metadata and its rings).
  auto object_series = [&](std::size_t i) {
    std::vector<std::size_t> one{i};
    return window_from_spool(meta, 0, meta.sections.empty() ? 0 : meta.sections.size() - 1, curated, names,
                             curated_of, one);
  };

  std::vector<double> planes;
  for (const Section& sec : meta.sections) planes.push_back(sec.z);
  // Blocks must see every slab within δ above their own (the certificate's context) and a
  // section beyond it; a thinner-than-δ stack widens the halo.
  out.plan = plan_blocks(planes, blocks.slabs_per_block, blocks.halo);
  for (BlockSpan& b : out.plan) {
    const long ce = context_end(planes, b.end_slab, std::max(forest_delta, 0.0));
    const long need = std::min<long>(static_cast<long>(planes.size()) - 1, ce + 1);
    if (need > static_cast<long>(b.window_last)) b.window_last = static_cast<std::size_t>(need);
  }
  const std::uint64_t fingerprint = fingerprint_of(meta, section_hashes, options, forest_delta, blocks);

  // 2. Every object's outlines settled over the whole series (the tiler's one step that reaches
  // beyond a slab: crossing points carried from section to section), so that a block tiles its
  // slabs from the very outlines the whole series would; one object at a time, spooled.
  Spools settled_spools(blocks.ranks);
  settled_spools[blocks.rank] = std::make_unique<Spool>(blocks.directory / (spool_stem + ".settled"), true, remove_own);
  Spool& my_settled = *settled_spools[blocks.rank];
  std::vector<SpoolIndex> settled_of(names.size());
  std::vector<SectionOutlines> settled(names.size());  // warnings and failures (rings spooled)
  {
    progress.begin_stage("Settling the outlines of " + std::to_string(names.size()) + " objects", 0.1);
    Progress inner;
    inner.follow_cancellation_of(&progress);
    parallel_for(names.size(), options.threads, [&](std::size_t i) {
      if (shared && i % blocks.ranks != blocks.rank) return;
      const Series obj = object_series(i);
      SectionOutlines so = settle_outlines(obj, clean_outlines(obj, names[i]), inner);
      if (!so.failed)
        for (std::size_t k = 0; k < so.rings.size(); ++k)
          if (!so.rings[k].empty()) settled_of[i].push_back({k, blocks.rank, my_settled.append(so.rings[k])});
      so.rings = {};
      settled[i] = std::move(so);
    }, progress);
    progress.throw_if_cancelled();
  }
  if (shared) {
    nlohmann::json list = nlohmann::json::array();
    for (std::size_t i = blocks.rank; i < names.size(); i += blocks.ranks) {
      nlohmann::json entries_json = nlohmann::json::array();
      for (const SpoolEntry& e : settled_of[i]) entries_json.push_back({e.section, e.offset});
      list.push_back({{"object", i}, {"failed", settled[i].failed}, {"failure", settled[i].failure},
                      {"warnings", settled[i].warnings}, {"rings", entries_json}});
    }
    exchange("settled", &my_settled, std::move(list), false,
             [&](std::size_t r, const nlohmann::json& objects, const fs::path& spool) {
               settled_spools[r] = std::make_unique<Spool>(spool, false, blocks.rank == 0);
               for (const auto& j : objects) {
                 const std::size_t i = j.at("object");
                 if (i >= names.size() || i % blocks.ranks != r)
                   throw IoError(spool.string() + ": object " + std::to_string(i) + " is not rank " +
                                 std::to_string(r) + "'s");
                 settled[i].failed = j.at("failed");
                 settled[i].failure = j.at("failure");
                 settled[i].warnings = j.at("warnings").get<std::vector<std::string>>();
                 for (const auto& e : j.at("rings"))
                   settled_of[i].push_back({e.at(0).get<std::size_t>(), r, e.at(1).get<std::uint64_t>()});
               }
             });
  }
  std::vector<std::size_t> all_objects;
  for (std::size_t i = 0; i < names.size(); ++i)
    if (!settled[i].failed) all_objects.push_back(i);  // the failed are reported by the merge
  out.spooled_bytes = my_curated.bytes() + my_settled.bytes();

  // The manifest: what the block files belong to. Another input or other options: start afresh.
  char fp[24];
  std::snprintf(fp, sizeof fp, "%016llx", static_cast<unsigned long long>(fingerprint));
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
    m["series"] = meta.source_path;
    m["sections"] = meta.sections.size();
    m["slabs_per_block"] = blocks.slabs_per_block;
    m["halo"] = blocks.halo;
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const BlockSpan& b : out.plan)
      list.push_back({{"block", b.index}, {"file", block_path({}, b.index).string()},
                      {"slabs", {b.first_slab, b.end_slab}},
                      {"sections", {meta.sections[b.window_first].index, meta.sections[b.window_last].index}}});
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
    const BlockSpan& span = out.plan[k];
    const BlockData b = compute_block(
        window_from_spool(meta, span.window_first, span.window_last, settled_spools, names, settled_of, all_objects),
        planes, span, options, forest_delta, fingerprint, inner);
    write_block(b, p);
    release_free_memory();
    ++out.computed;
    progress.advance(double(k + 1 - first) / double(last + 1 - first));
  }
  if (blocks.synchronize) blocks.synchronize();
  for (std::size_t k = 0; k < out.plan.size(); ++k)
    if (!block_is_current(block_path(blocks.directory, k), fingerprint, k)) out.missing.push_back(k);
  if (shared) {
    // Rank 0's view of the folder decides for all: ranks whose views differed (file system
    // caches) would otherwise part ways, some merging and some not, and wait for each other for
    // ever. A rank that then cannot read a block says so (IoError) and the run ends.
    nlohmann::json list(out.missing);
    std::optional<std::vector<std::size_t>> rank0;
    exchange("missing", nullptr, std::move(list), false, [&](std::size_t r, const nlohmann::json& missing, const fs::path&) {
      if (r == 0) rank0 = missing.get<std::vector<std::size_t>>();
    });
    if (blocks.rank != 0 && rank0) out.missing = std::move(*rank0);
  }
  out.blocks_seconds = seconds_since(tb);
  // Under MPI with one file per object, the ranks merge a share of the objects each (those i
  // with i % ranks == rank), write their files and hand rank 0 their reports; else rank 0 merges.
  const bool share_merge = shared && static_cast<bool>(blocks.write_object);
  // (All ranks agree on complete(): rank 0's verdict. Rank 0 removes the hand-over files when it
  // returns, so when none merges they all wait until each has read them.)
  if (shared && !out.complete()) blocks.synchronize();
  if (!out.complete() || (blocks.rank != 0 && !share_merge)) {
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
  for (std::size_t k = 0; k < data.size() && blocks.rank == 0; ++k) {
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
          std::to_string(meta.sections[s].index) + "-" +
          std::to_string(meta.sections[std::min(s + 1, meta.sections.size() - 1)].index) + "): blocks " +
          std::to_string(k) + " and " + std::to_string(owner_of(key.second)) +
          " made different triangles (re-run with a larger --halo)");
    }
  }

  std::vector<ObjectReport> reports(names.size());
  std::vector<std::vector<std::pair<std::size_t, const BlockObject*>>> pieces(names.size());
  for (std::size_t k = 0; k < data.size(); ++k)
    for (const BlockObject& ob : data[k].objects) pieces[position.at(ob.name)].emplace_back(k, &ob);
  const std::size_t threads = parallel_threads(names.size(), options.threads);
  std::atomic<std::size_t> merged_here{0};
  auto merge_one = [&](std::size_t i) {
    if (share_merge && i % blocks.ranks != blocks.rank) return;
    ++merged_here;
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
    // The object's pieces, one per block it is in, welded where consecutive blocks meet: read
    // from the block files as each pass needs them, never all at once.
    const auto& list = pieces[i];
    MeshPieces mp;
    mp.count = list.size();
    mp.weld_z.assign(list.size(), std::nan(""));
    for (std::size_t q = 1; q < list.size(); ++q) {
      const std::size_t k = list[q].first;
      if (list[q - 1].first + 1 == k && out.plan[k].first_slab >= 0)
        mp.weld_z[q] = planes[static_cast<std::size_t>(out.plan[k].first_slab)];
    }
    mp.read = [&, list](std::size_t q) {
      return std::make_shared<const SurfaceMesh>(
          read_piece(block_path(blocks.directory, list[q].first), list[q].second->owned_offset));
    };
    const WeldedPieces welded(std::move(mp));
    if (options.certify) {
      const Series obj = object_series(i);
      certify_object(r, obj, clean_outlines(obj, r.name), welded, progress);
    }
    if (blocks.write_object) {
      // Written piece by piece: the merge holds only the pieces in hand.
      blocks.write_object(names, i, r, welded);
      const auto [area, volume] = options.certify ? std::make_pair(r.certificate.area, r.certificate.volume)
                                                  : area_and_volume(welded);
      r.released = MeshFigures{welded.triangles(), welded.vertices(), area, volume};
    } else {
      r.tiled.mesh = weld_pieces(welded);
    }
  };
  parallel_for(names.size(), threads, merge_one, progress);
  progress.throw_if_cancelled();
  out.objects_merged = merged_here;
  if (share_merge) {
    nlohmann::json list = nlohmann::json::array();
    if (blocks.rank != 0)
      for (std::size_t i = blocks.rank; i < names.size(); i += blocks.ranks)
        list.push_back({{"object", i}, {"report", object_report_json(reports[i])}});
    exchange("merged", nullptr, std::move(list), true,
             [&](std::size_t r, const nlohmann::json& objects, const fs::path&) {
               for (const auto& j : objects) {
                 const std::size_t i = j.at("object");
                 if (i >= names.size() || i % blocks.ranks != r)
                   throw IoError(spool_path(r, "merged.json").string() + ": object " + std::to_string(i) +
                                 " is not rank " + std::to_string(r) + "'s");
                 reports[i] = object_report_from_json(j.at("report"));
               }
             });
    if (blocks.rank != 0) {
      out.merge_seconds = seconds_since(tm);
      result.wall_seconds = seconds_since(t0);
      return out;
    }
  }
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
    const std::string held = held_triangles_warning(j.value("held_triangles", std::size_t(0)));
    for (const auto& w : j.value("warnings", std::vector<std::string>{}))
      if (w != held && std::find(sp.warnings.begin(), sp.warnings.end(), w) == sp.warnings.end()) sp.warnings.push_back(w);
  }
  // One warning for the run, with the blocks' counts summed (halos included).
  if (result.separation && result.separation->held_triangles)
    result.separation->warnings.push_back(held_triangles_warning(result.separation->held_triangles) +
                                          " (summed over the blocks, halos included)");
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
  j["spooled_bytes"] = b.spooled_bytes;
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
