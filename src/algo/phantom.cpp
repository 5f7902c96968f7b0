// Synthetic neuropil phantom: see phantom.h.
//
// Every object is an implicit function per section (negative inside): tubes cut by the section
// plane give ellipses (with a few Fourier harmonics of the radius), dendritic spines are 3-D
// capsules (necks) and spheres (heads), the mitochondrion's hole is subtracted, the field of
// view clips everything, and a smooth value noise of amplitude xy_noise adds tracing detail.
// The zero level set is traced by marching squares (inside on the left, so filled regions come
// out counter-clockwise and holes clockwise; loops of one level set never cross), then resampled
// along its length at points_per_micron.
//
// Gaps: axon and mitochondrion paths are drawn by rejection against the objects already placed
// (a separating-axis test on bounding ellipses per section). After tracing, each contour is
// checked against the contours already accepted on its section (segment distances with a
// bounding-box prefilter); where the gap is short the object's implicit function is carved by the
// signed distance to its neighbours and traced again; what still fails is dropped and recorded.
// A final pass re-verifies every section and drops (with a record) until the gap holds.
//
// Determinism: a private splitmix64 generator, and the traced points are rounded to 1e-9 um, so
// last-bit differences between math libraries do not reach the output.
#include "algo/phantom.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/errors.h"

namespace um {
namespace {

constexpr double kPi = 3.14159265358979323846;

// ---------------------------------------------------------------------------------------------
// Random numbers

struct Rng {
  std::uint64_t s;
  explicit Rng(std::uint64_t seed) : s(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double sign() { return (next() >> 63) ? 1.0 : -1.0; }
};

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  Rng r(a * 0x9E3779B97F4A7C15ull ^ (b + 0x632BE59BD9B4E019ull));
  return r.next();
}

// ---------------------------------------------------------------------------------------------
// Planar geometry helpers

double orient(Vec2 a, Vec2 b, Vec2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

bool on_segment(Vec2 a, Vec2 b, Vec2 p) {
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}

bool segments_intersect(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const double d1 = orient(c, d, a), d2 = orient(c, d, b), d3 = orient(a, b, c), d4 = orient(a, b, d);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) return true;
  if (d1 == 0 && on_segment(c, d, a)) return true;
  if (d2 == 0 && on_segment(c, d, b)) return true;
  if (d3 == 0 && on_segment(a, b, c)) return true;
  if (d4 == 0 && on_segment(a, b, d)) return true;
  return false;
}

double point_segment_d2(Vec2 p, Vec2 a, Vec2 b) { return distance2_point_segment(p, a, b); }

double segment_segment_d2(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  if (segments_intersect(a, b, c, d)) return 0.0;
  return std::min(std::min(point_segment_d2(a, c, d), point_segment_d2(b, c, d)),
                  std::min(point_segment_d2(c, a, b), point_segment_d2(d, a, b)));
}

bool point_in_ring(Vec2 p, const std::vector<Vec2>& r) {
  bool in = false;
  const std::size_t n = r.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    if ((r[i].y > p.y) != (r[j].y > p.y)) {
      const double x = r[j].x + (p.y - r[j].y) * (r[i].x - r[j].x) / (r[i].y - r[j].y);
      if (p.x < x) in = !in;
    }
  }
  return in;
}

double box_gap(const Box2& a, const Box2& b) {
  const double dx = std::max(0.0, std::max(a.lo.x - b.hi.x, b.lo.x - a.hi.x));
  const double dy = std::max(0.0, std::max(a.lo.y - b.hi.y, b.lo.y - a.hi.y));
  return std::sqrt(dx * dx + dy * dy);
}

/// Smallest distance between the outlines of two closed rings (0 when they cross or one holds
/// the other), or a value > limit when their boxes are farther apart than limit.
double ring_distance(const std::vector<Vec2>& A, const Box2& ba, const std::vector<Vec2>& B,
                     const Box2& bb, double limit) {
  const double bg = box_gap(ba, bb);
  if (bg > limit) return bg;
  auto edges_near = [limit](const std::vector<Vec2>& R, const Box2& other) {
    std::vector<std::size_t> idx;
    Box2 e = other;
    e.lo.x -= limit; e.lo.y -= limit; e.hi.x += limit; e.hi.y += limit;
    for (std::size_t i = 0; i < R.size(); ++i) {
      const Vec2 p = R[i], q = R[(i + 1) % R.size()];
      if (std::max(p.x, q.x) < e.lo.x || std::min(p.x, q.x) > e.hi.x ||
          std::max(p.y, q.y) < e.lo.y || std::min(p.y, q.y) > e.hi.y)
        continue;
      idx.push_back(i);
    }
    return idx;
  };
  const auto ia = edges_near(A, bb), ib = edges_near(B, ba);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i : ia) {
    const Vec2 a = A[i], b = A[(i + 1) % A.size()];
    for (std::size_t j : ib) {
      const double d2 = segment_segment_d2(a, b, B[j], B[(j + 1) % B.size()]);
      if (d2 < best) best = d2;
      if (best == 0) return 0.0;
    }
  }
  if (point_in_ring(A[0], B) || point_in_ring(B[0], A)) return 0.0;
  return std::isfinite(best) ? std::sqrt(best) : std::max(bg, limit * 2 + 1);
}

bool ring_is_simple(const std::vector<Vec2>& r) {
  const std::size_t n = r.size();
  if (n < 3) return false;
  for (std::size_t i = 0; i < n; ++i)
    if (r[i] == r[(i + 1) % n]) return false;
  struct E { double xlo, xhi; std::size_t i; };
  std::vector<E> es(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 p = r[i], q = r[(i + 1) % n];
    es[i] = {std::min(p.x, q.x), std::max(p.x, q.x), i};
  }
  std::sort(es.begin(), es.end(), [](const E& a, const E& b) { return a.xlo < b.xlo || (a.xlo == b.xlo && a.i < b.i); });
  for (std::size_t s = 0; s < n; ++s) {
    const std::size_t i = es[s].i;
    const Vec2 a = r[i], b = r[(i + 1) % n];
    for (std::size_t t = s + 1; t < n && es[t].xlo <= es[s].xhi; ++t) {
      const std::size_t j = es[t].i;
      const Vec2 c = r[j], d = r[(j + 1) % n];
      const bool adjacent = (j == (i + 1) % n) || (i == (j + 1) % n);
      if (adjacent) {
        // Shared vertex: only a fold back along the same line is a self-intersection.
        const Vec2 s0 = (j == (i + 1) % n) ? a : b, m = (j == (i + 1) % n) ? b : a;
        const Vec2 e0 = (j == (i + 1) % n) ? d : c;
        if (n == 3) continue;
        if (orient(s0, m, e0) == 0 && ((s0.x - m.x) * (e0.x - m.x) + (s0.y - m.y) * (e0.y - m.y)) > 0) return false;
        continue;
      }
      if (std::max(a.y, b.y) < std::min(c.y, d.y) || std::max(c.y, d.y) < std::min(a.y, b.y)) continue;
      if (segments_intersect(a, b, c, d)) return false;
    }
  }
  return true;
}

double ring_length(const std::vector<Vec2>& r) {
  double L = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const Vec2 d = r[(i + 1) % r.size()] - r[i];
    L += std::sqrt(d.x * d.x + d.y * d.y);
  }
  return L;
}

std::vector<Vec2> resample(const std::vector<Vec2>& r, std::size_t n) {
  const double L = ring_length(r);
  std::vector<Vec2> out;
  out.reserve(n);
  std::size_t seg = 0;
  double seg_start = 0;
  Vec2 d = r[1 % r.size()] - r[0];
  double seg_len = std::sqrt(d.x * d.x + d.y * d.y);
  for (std::size_t k = 0; k < n; ++k) {
    const double s = L * static_cast<double>(k) / static_cast<double>(n);
    while (seg_start + seg_len < s && seg + 1 < r.size()) {
      seg_start += seg_len;
      ++seg;
      d = r[(seg + 1) % r.size()] - r[seg];
      seg_len = std::sqrt(d.x * d.x + d.y * d.y);
    }
    const double t = seg_len > 0 ? std::clamp((s - seg_start) / seg_len, 0.0, 1.0) : 0.0;
    out.push_back(r[seg] + t * d);
  }
  return out;
}

double round_coord(double v) { return std::round(v * 1e9) / 1e9; }

// ---------------------------------------------------------------------------------------------
// The 3-D model

struct Tube {
  double bx = 0, by = 0, zref = 0, vx = 0, vy = 0;  // centre at zref, drift per unit z
  double nx = 1, ny = 0;                            // horizontal unit vector of the wiggle
  double a1 = 0, w1 = 0, p1 = 0, a2 = 0, w2 = 0, p2 = 0;
  double br_D = 0, br_v = 0, br_z = 0, br_nx = 0, br_ny = 0;  // branch offset (0: none)
  double r0 = 0.1, rmod = 0, rw = 0, rp = 0;
  double bump_r = 0, bump_z = 0, bump_w = 1;
  double zmin = -1e9, zmax = 1e9, cap_lo = 0, cap_hi = 0;
  double h[5]{}, ph[5]{}, phr[5]{};

  Vec2 centre(double z) const {
    const double t = z - zref;
    const double s1 = a1 * std::sin(w1 * z + p1), s2 = a2 * std::sin(w2 * z + p2);
    const double dl = std::sqrt(vx * vx + vy * vy);
    const double ux = dl > 0 ? vx / dl : 0, uy = dl > 0 ? vy / dl : 0;
    Vec2 c{bx + vx * t + nx * s1 + ux * s2, by + vy * t + ny * s1 + uy * s2};
    if (br_D != 0 && z > br_z) {
      const double off = br_D * std::tanh((z - br_z) * br_v / std::abs(br_D));
      c.x += off * br_nx;
      c.y += off * br_ny;
    }
    return c;
  }
  double radius(double z) const {
    if (z < zmin || z > zmax) return 0;
    double r = r0 * (1 + rmod * std::sin(rw * z + rp));
    if (bump_r > 0) r += (bump_r - r) * std::exp(-((z - bump_z) / bump_w) * ((z - bump_z) / bump_w));
    if (cap_hi > 0 && z > zmax - cap_hi) {
      const double t = (z - (zmax - cap_hi)) / cap_hi;
      r *= std::sqrt(std::max(0.0, 1 - t * t));
    }
    if (cap_lo > 0 && z < zmin + cap_lo) {
      const double t = ((zmin + cap_lo) - z) / cap_lo;
      r *= std::sqrt(std::max(0.0, 1 - t * t));
    }
    return r;
  }
};

struct Spine {
  Vec3 p0, head;  // neck from p0 (on the shaft axis) to the head centre
  double rn = 0.05, rh = 0.2;
};

struct Object {
  std::string name;
  Color border, fill;
  std::vector<Tube> tubes, holes;
  std::vector<Spine> spines;
  std::uint64_t key = 0;
};

// Primitives of one object cut by one section plane.
struct Ell {
  double cx, cy, ux, uy, a, b;
  double hc[5]{}, hs[5]{};
  double reach;  // bound on the distance from the centre to the outline
};
struct Cap3 { Vec3 p0, p1; double r; Box2 box; Vec2 q0, q1; };
struct Sph { Vec3 c; double r; };
struct Shape {
  std::vector<Ell> ells, holes;
  std::vector<Cap3> caps;
  std::vector<Sph> sphs;
  bool empty() const { return ells.empty() && caps.empty() && sphs.empty(); }
};

/// A bounding ellipse for the rejection test (a == b for discs).
struct Bound { double cx, cy, ux, uy, a, b; };

double support(const Bound& e, double dx, double dy) {
  const double p = (dx * e.ux + dy * e.uy) * e.a, q = (-dx * e.uy + dy * e.ux) * e.b;
  return std::sqrt(p * p + q * q);
}

/// True when a separating axis proves the two ellipses at least `gap` apart.
bool separated(const Bound& A, const Bound& B, double gap) {
  double dirs[12][2];
  int n = 0;
  const double cx = B.cx - A.cx, cy = B.cy - A.cy, cl = std::sqrt(cx * cx + cy * cy);
  if (cl > 0) { dirs[n][0] = cx / cl; dirs[n][1] = cy / cl; ++n; }
  dirs[n][0] = A.ux; dirs[n][1] = A.uy; ++n;
  dirs[n][0] = -A.uy; dirs[n][1] = A.ux; ++n;
  dirs[n][0] = B.ux; dirs[n][1] = B.uy; ++n;
  dirs[n][0] = -B.uy; dirs[n][1] = B.ux; ++n;
  for (int k = 0; k < 6; ++k) {
    dirs[n][0] = std::cos(kPi * k / 6.0 + 0.1);
    dirs[n][1] = std::sin(kPi * k / 6.0 + 0.1);
    ++n;
  }
  for (int i = 0; i < n; ++i) {
    const double dx = dirs[i][0], dy = dirs[i][1];
    if (std::abs(cx * dx + cy * dy) - support(A, dx, dy) - support(B, dx, dy) >= gap) return true;
  }
  return false;
}

Ell tube_ellipse(const Tube& t, double z, double r) {
  const double dz = 1e-3;
  const Vec2 c = t.centre(z), cp = t.centre(z + dz), cm = t.centre(z - dz);
  const double dx = (cp.x - cm.x) / (2 * dz), dy = (cp.y - cm.y) / (2 * dz);
  const double s = std::sqrt(dx * dx + dy * dy);
  Ell e{};
  e.cx = c.x;
  e.cy = c.y;
  e.ux = s > 1e-9 ? dx / s : 1.0;
  e.uy = s > 1e-9 ? dy / s : 0.0;
  e.a = r * std::sqrt(1 + s * s);
  e.b = r;
  double hsum = 0;
  for (int k = 2; k <= 4; ++k) {
    const double ph = t.ph[k] + t.phr[k] * z;
    e.hc[k] = t.h[k] * std::cos(ph);
    e.hs[k] = t.h[k] * std::sin(ph);
    hsum += std::abs(t.h[k]);
  }
  e.reach = std::max(e.a, e.b) * (1 + hsum);
  return e;
}

Shape shape_at(const Object& o, double z) {
  Shape sh;
  for (const Tube& t : o.tubes) {
    const double r = t.radius(z);
    if (r > 0.01) sh.ells.push_back(tube_ellipse(t, z, r));
  }
  for (const Tube& t : o.holes) {
    const double r = t.radius(z);
    if (r > 0.012) sh.holes.push_back(tube_ellipse(t, z, r));
  }
  for (const Spine& s : o.spines) {
    // Neck: the part of the axis within rn of the plane.
    const double z0 = s.p0.z, z1 = s.head.z;
    double tlo = 0, thi = 1;
    if (z1 != z0) {
      double ta = (z - s.rn - z0) / (z1 - z0), tb = (z + s.rn - z0) / (z1 - z0);
      if (ta > tb) std::swap(ta, tb);
      tlo = std::max(0.0, ta);
      thi = std::min(1.0, tb);
    } else if (std::abs(z - z0) > s.rn) {
      tlo = 1;
      thi = 0;
    }
    if (tlo <= thi) {
      Cap3 c{s.p0, s.head, s.rn, {}, {}, {}};
      c.q0 = {s.p0.x + tlo * (s.head.x - s.p0.x), s.p0.y + tlo * (s.head.y - s.p0.y)};
      c.q1 = {s.p0.x + thi * (s.head.x - s.p0.x), s.p0.y + thi * (s.head.y - s.p0.y)};
      for (double t : {tlo, thi}) {
        const Vec2 p{s.p0.x + t * (s.head.x - s.p0.x), s.p0.y + t * (s.head.y - s.p0.y)};
        c.box.extend(Vec2{p.x - s.rn, p.y - s.rn});
        c.box.extend(Vec2{p.x + s.rn, p.y + s.rn});
      }
      sh.caps.push_back(c);
    }
    if (std::abs(z - s.head.z) < s.rh) sh.sphs.push_back({s.head, s.rh});
  }
  return sh;
}

std::vector<Bound> bounds_of(const Shape& sh, double pad) {
  std::vector<Bound> b;
  for (const Ell& e : sh.ells) {
    const double k = e.reach / std::max(e.a, e.b);
    b.push_back({e.cx, e.cy, e.ux, e.uy, e.a * k + pad, e.b * k + pad});
  }
  for (const Cap3& c : sh.caps) {
    // The neck piece (a capsule of radius r around the axis part [q0, q1]) lies in the
    // rectangle of half-sizes (L/2 + r, r), hence in the ellipse of half-axes sqrt(2) times those.
    const double dx = c.q1.x - c.q0.x, dy = c.q1.y - c.q0.y, L = std::sqrt(dx * dx + dy * dy);
    const double ux = L > 1e-12 ? dx / L : 1.0, uy = L > 1e-12 ? dy / L : 0.0;
    b.push_back({0.5 * (c.q0.x + c.q1.x), 0.5 * (c.q0.y + c.q1.y), ux, uy,
                 std::sqrt(2.0) * (0.5 * L + c.r) + pad, std::sqrt(2.0) * c.r + pad});
  }
  for (const Sph& s : sh.sphs) b.push_back({s.c.x, s.c.y, 1, 0, s.r + pad, s.r + pad});
  return b;
}

double ell_f(const Ell& e, double x, double y) {
  const double dx = x - e.cx, dy = y - e.cy;
  const double u = (dx * e.ux + dy * e.uy) / e.a, v = (-dx * e.uy + dy * e.ux) / e.b;
  const double rho = std::sqrt(u * u + v * v);
  const double m = std::min(e.a, e.b);
  if (rho < 1e-12) return -m;
  const double c1 = u / rho, s1 = v / rho;
  double ck = c1, sk = s1, R = 1;
  for (int k = 2; k <= 4; ++k) {
    const double cn = ck * c1 - sk * s1, sn = sk * c1 + ck * s1;
    ck = cn;
    sk = sn;
    R += e.hc[k] * ck - e.hs[k] * sk;
  }
  return (rho - R) * m;
}

double cap_f(const Cap3& c, double x, double y, double z) {
  const double abx = c.p1.x - c.p0.x, aby = c.p1.y - c.p0.y, abz = c.p1.z - c.p0.z;
  const double apx = x - c.p0.x, apy = y - c.p0.y, apz = z - c.p0.z;
  const double L = abx * abx + aby * aby + abz * abz;
  const double t = std::clamp(L > 0 ? (apx * abx + apy * aby + apz * abz) / L : 0.0, 0.0, 1.0);
  const double qx = apx - t * abx, qy = apy - t * aby, qz = apz - t * abz;
  return std::sqrt(qx * qx + qy * qy + qz * qz) - c.r;
}

/// Smooth value noise in [-1, 1] on a lattice of `cell` microns, distinct per key.
double value_noise(std::uint64_t key, double x, double y, double cell) {
  const double gx = x / cell, gy = y / cell;
  const double fx = std::floor(gx), fy = std::floor(gy);
  const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy);
  const double tx = gx - fx, ty = gy - fy;
  const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
  auto h = [key](std::int64_t i, std::int64_t j) {
    const std::uint64_t v = mix(key, static_cast<std::uint64_t>(i) * 0x100000001B3ull ^ static_cast<std::uint64_t>(j));
    return static_cast<double>(v >> 11) * (2.0 / 9007199254740992.0) - 1.0;
  };
  const double v00 = h(ix, iy), v10 = h(ix + 1, iy), v01 = h(ix, iy + 1), v11 = h(ix + 1, iy + 1);
  return (v00 * (1 - sx) + v10 * sx) * (1 - sy) + (v01 * (1 - sx) + v11 * sx) * sy;
}

// ---------------------------------------------------------------------------------------------
// Tracing

struct Placed {
  int obj;
  std::vector<Vec2> pts;
  Box2 box;
};

struct Grid {
  double x0 = 0, y0 = 0, h = 0.01;
  int nx = 0, ny = 0;
  std::vector<double> f;
  double& at(int i, int j) { return f[static_cast<std::size_t>(j) * nx + i]; }
  double at(int i, int j) const { return f[static_cast<std::size_t>(j) * nx + i]; }
};

std::vector<std::vector<Vec2>> march(const Grid& g) {
  const int nx = g.nx, ny = g.ny;
  const std::size_t ne = static_cast<std::size_t>(nx) * ny * 2;
  std::vector<int> next(ne, -1);
  auto hid = [nx](int i, int j) { return (j * nx + i) * 2; };
  auto vid = [nx](int i, int j) { return (j * nx + i) * 2 + 1; };
  for (int j = 0; j + 1 < ny; ++j) {
    for (int i = 0; i + 1 < nx; ++i) {
      const double f[4] = {g.at(i, j), g.at(i + 1, j), g.at(i + 1, j + 1), g.at(i, j + 1)};
      const bool in[4] = {f[0] < 0, f[1] < 0, f[2] < 0, f[3] < 0};
      const int n_in = in[0] + in[1] + in[2] + in[3];
      if (n_in == 0 || n_in == 4) continue;
      const int edge[4] = {hid(i, j), vid(i + 1, j), hid(i, j + 1), vid(i, j)};
      int exits[2], entries[2], nxit = 0, nent = 0;
      for (int k = 0; k < 4; ++k) {
        const bool a = in[k], b = in[(k + 1) % 4];
        if (a && !b) exits[nxit++] = k;
        if (!a && b) entries[nent++] = k;
      }
      if (nxit == 1) {
        next[edge[exits[0]]] = edge[entries[0]];
      } else {
        const bool centre_in = (f[0] + f[1] + f[2] + f[3]) < 0;
        for (int q = 0; q < 2; ++q) {
          const int k = exits[q];
          const int to = centre_in ? (k + 1) % 4 : (k + 3) % 4;
          next[edge[k]] = edge[to];
        }
      }
    }
  }
  auto point = [&](int id) {
    const int cell = id / 2;
    const int i = cell % nx, j = cell / nx;
    const double f0 = g.at(i, j);
    const double f1 = (id & 1) ? g.at(i, j + 1) : g.at(i + 1, j);
    const double t = f0 / (f0 - f1);
    const double x = g.x0 + i * g.h, y = g.y0 + j * g.h;
    return (id & 1) ? Vec2{x, y + t * g.h} : Vec2{x + t * g.h, y};
  };
  std::vector<std::vector<Vec2>> loops;
  for (std::size_t s = 0; s < ne; ++s) {
    if (next[s] < 0) continue;
    std::vector<Vec2> loop;
    int e = static_cast<int>(s);
    while (e >= 0 && next[e] >= 0) {
      loop.push_back(point(e));
      const int n = next[e];
      next[e] = -1;
      e = n;
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

struct Tracer {
  const PhantomOptions& opt;
  double h;  // grid step

  /// Implicit function of object `o` cut at z, on a grid covering it; optional carving away
  /// from `obstacles` (contours of other objects) by `carve_gap`.
  std::vector<std::vector<Vec2>> trace(const Object& o, const Shape& sh, double z, int section,
                                       const std::vector<const Placed*>& obstacles,
                                       double carve_gap) const {
    Box2 bb;
    std::vector<Box2> eb, sb;
    for (const Ell& e : sh.ells) {
      Box2 b;
      b.extend(Vec2{e.cx - e.reach, e.cy - e.reach});
      b.extend(Vec2{e.cx + e.reach, e.cy + e.reach});
      eb.push_back(b);
      bb.extend(b);
    }
    for (const Cap3& c : sh.caps) bb.extend(c.box);
    for (const Sph& s : sh.sphs) {
      Box2 b;
      b.extend(Vec2{s.c.x - s.r, s.c.y - s.r});
      b.extend(Vec2{s.c.x + s.r, s.c.y + s.r});
      sb.push_back(b);
      bb.extend(b);
    }
    const double F = opt.field_size;
    const double pad = 2 * opt.xy_noise + 3 * h;
    Grid g;
    g.h = h;
    const double lox = std::max(bb.lo.x - pad, -2 * h), loy = std::max(bb.lo.y - pad, -2 * h);
    const double hix = std::min(bb.hi.x + pad, F + 2 * h), hiy = std::min(bb.hi.y + pad, F + 2 * h);
    if (!(hix > lox && hiy > loy)) return {};
    g.x0 = std::floor(lox / h) * h;
    g.y0 = std::floor(loy / h) * h;
    g.nx = static_cast<int>(std::ceil((hix - g.x0) / h)) + 2;
    g.ny = static_cast<int>(std::ceil((hiy - g.y0) / h)) + 2;
    g.f.assign(static_cast<std::size_t>(g.nx) * g.ny, 1.0);
    const std::uint64_t nkey = mix(o.key, static_cast<std::uint64_t>(section));
    const double cell = 0.03;
    // Obstacle prefilter
    std::vector<const Placed*> obs;
    if (!obstacles.empty()) {
      Box2 gb;
      gb.extend(Vec2{g.x0, g.y0});
      gb.extend(Vec2{g.x0 + g.nx * h, g.y0 + g.ny * h});
      for (const Placed* p : obstacles)
        if (box_gap(p->box, gb) < carve_gap + h) obs.push_back(p);
    }
    for (int j = 0; j < g.ny; ++j) {
      const double y = g.y0 + j * h;
      for (int i = 0; i < g.nx; ++i) {
        const double x = g.x0 + i * h;
        double f = 1.0;
        for (std::size_t k = 0; k < sh.ells.size(); ++k) {
          const Box2& b = eb[k];
          if (x < b.lo.x - pad || x > b.hi.x + pad || y < b.lo.y - pad || y > b.hi.y + pad) continue;
          f = std::min(f, ell_f(sh.ells[k], x, y));
        }
        for (const Cap3& c : sh.caps) {
          if (x < c.box.lo.x - pad || x > c.box.hi.x + pad || y < c.box.lo.y - pad || y > c.box.hi.y + pad) continue;
          f = std::min(f, cap_f(c, x, y, z));
        }
        for (std::size_t k = 0; k < sh.sphs.size(); ++k) {
          const Box2& b = sb[k];
          if (x < b.lo.x - pad || x > b.hi.x + pad || y < b.lo.y - pad || y > b.hi.y + pad) continue;
          const Sph& s = sh.sphs[k];
          const double dx = x - s.c.x, dy = y - s.c.y, dz = z - s.c.z;
          f = std::min(f, std::sqrt(dx * dx + dy * dy + dz * dz) - s.r);
        }
        if (f < 1.0) {
          for (const Ell& e : sh.holes) f = std::max(f, -ell_f(e, x, y));
          if (opt.xy_noise > 0 && std::abs(f) < 2 * opt.xy_noise + h)
            f += opt.xy_noise * value_noise(nkey, x, y, cell);
          f = std::max(f, std::max(std::max(-x, x - F), std::max(-y, y - F)));
          if (!obs.empty() && f < 2 * h) {
            double sd = std::numeric_limits<double>::infinity();
            // Signed distance to the union of the obstacles (negative inside).
            std::size_t a = 0;
            while (a < obs.size()) {
              std::size_t b = a;
              double d2 = std::numeric_limits<double>::infinity();
              bool inside = false;
              while (b < obs.size() && obs[b]->obj == obs[a]->obj) {
                const auto& R = obs[b]->pts;
                for (std::size_t q = 0; q < R.size(); ++q)
                  d2 = std::min(d2, point_segment_d2({x, y}, R[q], R[(q + 1) % R.size()]));
                if (point_in_ring({x, y}, R)) inside = !inside;
                ++b;
              }
              const double d = std::sqrt(d2);
              sd = std::min(sd, inside ? -d : d);
              a = b;
            }
            f = std::max(f, carve_gap - sd);
          }
        }
        if (f == 0) f = 1e-15;
        g.at(i, j) = f;
      }
    }
    auto loops = march(g);
    std::vector<std::vector<Vec2>> out;
    const double min_area = 4e-4;
    for (auto& L : loops) {
      std::vector<Vec2> r;
      for (const Vec2& p : L)
        if (r.empty() || !(p == r.back())) r.push_back(p);
      while (r.size() > 1 && r.front() == r.back()) r.pop_back();
      if (r.size() < 3 || std::abs(signed_area(r)) < min_area) continue;
      const std::size_t n = std::max<std::size_t>(
          12, static_cast<std::size_t>(std::llround(ring_length(r) * opt.points_per_micron)));
      auto finish = [](std::vector<Vec2> q) {
        std::vector<Vec2> o2;
        for (Vec2 p : q) {
          p = {round_coord(p.x), round_coord(p.y)};
          if (o2.empty() || !(p == o2.back())) o2.push_back(p);
        }
        while (o2.size() > 1 && o2.front() == o2.back()) o2.pop_back();
        return o2;
      };
      std::vector<Vec2> rs = finish(resample(r, n));
      const bool ok_orient = (signed_area(rs) > 0) == (signed_area(r) > 0);
      if (rs.size() >= 3 && ok_orient && ring_is_simple(rs)) {
        out.push_back(std::move(rs));
      } else {
        std::vector<Vec2> raw = finish(r);
        if (raw.size() >= 12 && ring_is_simple(raw)) out.push_back(std::move(raw));
      }
    }
    // A hole must lie inside an outer contour of the same trace.
    std::vector<std::vector<Vec2>> kept;
    for (std::size_t i = 0; i < out.size(); ++i) {
      if (signed_area(out[i]) < 0) {
        bool inside = false;
        for (std::size_t j = 0; j < out.size() && !inside; ++j)
          if (j != i && signed_area(out[j]) > 0 && point_in_ring(out[i][0], out[j])) inside = true;
        if (!inside) continue;
      }
      kept.push_back(out[i]);
    }
    return kept;
  }
};

Color hsv(double hue, double s, double v) {
  const Color c = Color::from_hsv(hue, s, v);
  auto q3 = [](float x) { return static_cast<float>(std::round(x * 1000.0) / 1000.0); };
  return {q3(c.r), q3(c.g), q3(c.b)};
}

std::string object_name(char prefix, int i) {
  std::string n = std::to_string(i);
  if (n.size() < 2) n = "0" + n;
  return std::string(1, prefix) + n;
}

void random_harmonics(Tube& t, Rng& rng, double amp) {
  for (int k = 2; k <= 4; ++k) {
    t.h[k] = amp * rng.uniform(0.3, 1.0) / (k - 1);
    t.ph[k] = rng.uniform(0, 2 * kPi);
    t.phr[k] = rng.uniform(-3, 3);
  }
}

}  // namespace

Series generate_phantom(const PhantomOptions& opt) {
  if (opt.sections < 1) throw Error("phantom: sections must be at least 1");
  if (!(opt.section_thickness > 0) || !(opt.field_size > 0.5))
    throw Error("phantom: section_thickness must be positive and field_size at least 0.5 microns");
  if (opt.axons < 0 || opt.dendrite_spines < 0 || opt.points_per_micron < 1 || opt.min_gap < 0 ||
      opt.xy_noise < 0 || opt.overlap_pairs < 0)
    throw Error("phantom: counts, densities, gaps and noise must not be negative");

  Rng rng(mix(opt.seed, 0x5048414E544F4Dull));
  const int N = opt.sections;
  const double F = opt.field_size;

  Series series;
  series.name = "phantom";
  series.units = "microns";
  series.format = "phantom";
  series.source_path = "phantom:seed=" + std::to_string(opt.seed);
  series.default_thickness = opt.section_thickness;
  std::vector<double> zs(N);
  {
    double below = 0;
    for (int k = 0; k < N; ++k) {
      Section s;
      s.index = k + 1;
      s.thickness = opt.section_thickness * (1 + 0.1 * (2 * rng.uniform() - 1));
      below += s.thickness;
      zs[k] = below;
      series.sections.push_back(std::move(s));
    }
  }
  const double Z = zs[N - 1];
  const double zmid = 0.5 * Z;

  // ----- objects -----
  std::vector<Object> objs;
  int n_obj_colour = 0;
  auto colour = [&](Object& o) {
    const double hue = 0.07 + 0.61803398875 * n_obj_colour++;
    o.border = hsv(hue, 0.75, 1.0);
    o.fill = hsv(hue, 0.55, 0.8);
  };
  {  // dendrite
    Object d;
    d.name = "d01";
    d.key = mix(opt.seed, 1001);
    colour(d);
    Tube t;
    t.bx = 0.5 * F + rng.uniform(-0.15, 0.15) * F / 3;
    t.by = 0.5 * F + rng.uniform(-0.15, 0.15) * F / 3;
    t.zref = zmid;
    const double ang = rng.uniform(0, 2 * kPi), slope = rng.uniform(0.03, 0.12);
    t.vx = slope * std::cos(ang);
    t.vy = slope * std::sin(ang);
    t.nx = -std::sin(ang);
    t.ny = std::cos(ang);
    t.a1 = rng.uniform(0.05, 0.12);
    t.w1 = 2 * kPi / rng.uniform(2.5, 4.0);
    t.p1 = rng.uniform(0, 2 * kPi);
    t.a2 = rng.uniform(0.02, 0.06);
    t.w2 = 2 * kPi / rng.uniform(2.0, 3.5);
    t.p2 = rng.uniform(0, 2 * kPi);
    t.r0 = rng.uniform(0.28, 0.38);
    t.rmod = rng.uniform(0.04, 0.1);
    t.rw = 2 * kPi / rng.uniform(1.0, 2.0);
    t.rp = rng.uniform(0, 2 * kPi);
    random_harmonics(t, rng, 0.05);
    d.tubes.push_back(t);
    const int S = opt.dendrite_spines;
    const double phi0 = rng.uniform(0, 2 * kPi);
    for (int i = 0; i < S; ++i) {
      Spine s;
      const double band = (Z - 0.4) / std::max(1, S);
      double z0 = 0.2 + band * (i + 0.5) + rng.uniform(-0.25, 0.25) * band;
      z0 = std::clamp(z0, 0.0, Z);
      const double rs = t.radius(z0);
      double phi = phi0 + 2.39996323 * i + rng.uniform(-0.4, 0.4);
      s.rn = rng.uniform(0.045, 0.06);
      s.rh = rng.uniform(0.15, 0.25);
      const double len = rs + rng.uniform(0.22, 0.42) + 0.8 * s.rh;
      const double dz = rng.sign() * rng.uniform(0.08, 0.18);
      const Vec2 c = t.centre(z0);
      for (int attempt = 0; attempt < 8; ++attempt) {
        const double hx = c.x + len * std::cos(phi), hy = c.y + len * std::sin(phi);
        if (hx > s.rh + 0.05 && hx < F - s.rh - 0.05 && hy > s.rh + 0.05 && hy < F - s.rh - 0.05) break;
        phi += kPi / 4 * (attempt % 2 ? -1 : 1) * (attempt + 1);
      }
      s.p0 = {c.x, c.y, z0};
      s.head = {c.x + len * std::cos(phi), c.y + len * std::sin(phi), z0 + dz};
      d.spines.push_back(s);
    }
    objs.push_back(std::move(d));
  }

  // Placement bookkeeping: bounds per section of what is placed.
  std::vector<std::vector<Bound>> placed_bounds(N);
  const double bound_pad = 0.5 * opt.xy_noise + 0.004;
  auto register_bounds = [&](const Object& o) {
    for (int k = 0; k < N; ++k) {
      const auto b = bounds_of(shape_at(o, zs[k]), bound_pad);
      placed_bounds[k].insert(placed_bounds[k].end(), b.begin(), b.end());
    }
  };
  auto conflicts = [&](const Object& o, double gap) {
    int c = 0;
    for (int k = 0; k < N; ++k) {
      const auto b = bounds_of(shape_at(o, zs[k]), bound_pad);
      bool bad = false;
      for (const Bound& x : b) {
        // Keep the object inside the field with its centre.
        for (const Bound& y : placed_bounds[k])
          if (!separated(x, y, gap)) { bad = true; break; }
        if (bad) break;
      }
      c += bad;
    }
    return c;
  };
  // Smallest separating-axis gap of `o` to what is placed (a lower bound on the true gap), and
  // the unit direction in which moving `o` away from that neighbour widens it.
  auto clearance = [&](const Object& o, Vec2& away) {
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < N; ++k) {
      for (const Bound& x : bounds_of(shape_at(o, zs[k]), bound_pad)) {
        if (x.cx < 0.15 || x.cy < 0.15 || x.cx > F - 0.15 || x.cy > F - 0.15) continue;  // clipped away
        for (const Bound& y : placed_bounds[k]) {
          if (y.cx < 0.15 || y.cy < 0.15 || y.cx > F - 0.15 || y.cy > F - 0.15) continue;
          const double cx = x.cx - y.cx, cy = x.cy - y.cy, cl = std::sqrt(cx * cx + cy * cy);
          if (cl <= 0) continue;
          const double ux = cx / cl, uy = cy / cl;
          const double g = cl - support(x, ux, uy) - support(y, ux, uy);
          if (g < best) {
            best = g;
            away = {ux, uy};
          }
        }
      }
    }
    return best;
  };
  // Moves a conflict-free object towards its nearest neighbour until it passes within a few tens
  // of nanometres (tight packing), keeping it conflict-free.
  auto hug = [&](Object& o, double target) {
    for (int it = 0; it < 6; ++it) {
      Vec2 away;
      const double c = clearance(o, away);
      if (!std::isfinite(c) || c <= target + 0.002 || c > 0.6) return;
      bool moved_ok = false;
      for (double frac = 1.0; frac > 0.1 && !moved_ok; frac *= 0.5) {
        Object moved = o;
        const double step = frac * (c - target);
        for (Tube& t : moved.tubes) { t.bx -= step * away.x; t.by -= step * away.y; }
        for (Tube& t : moved.holes) { t.bx -= step * away.x; t.by -= step * away.y; }
        if (conflicts(moved, std::max(0.0, target - 0.004)) > 0) continue;
        o = std::move(moved);
        moved_ok = true;
      }
      if (!moved_ok) return;
    }
  };
  register_bounds(objs[0]);

  // Roles of the axons.
  const int A = opt.axons;
  auto role = [A](int r) { return A > 0 ? r % A : -1; };
  const int ax_end = role(0), ax_gap = A > 1 ? 1 : -1, ax_branch1 = role(2), ax_bouton = role(3),
            ax_branch2 = A > 4 ? 4 : -1;

  auto make_axon_tube = [&](Rng& r, double rad, double z_mid_t, double slope_lo, double slope_hi) {
    Tube t;
    t.bx = r.uniform(0.35, F - 0.35);
    t.by = r.uniform(0.35, F - 0.35);
    t.zref = z_mid_t;
    const double ang = r.uniform(0, 2 * kPi), slope = r.uniform(slope_lo, slope_hi);
    t.vx = slope * std::cos(ang);
    t.vy = slope * std::sin(ang);
    t.nx = -std::sin(ang);
    t.ny = std::cos(ang);
    t.a1 = r.uniform(0.05, 0.2);
    t.w1 = 2 * kPi / r.uniform(0.8, 2.0);
    t.p1 = r.uniform(0, 2 * kPi);
    t.a2 = r.uniform(0.02, 0.1);
    t.w2 = 2 * kPi / r.uniform(0.8, 2.0);
    t.p2 = r.uniform(0, 2 * kPi);
    t.r0 = rad;
    t.rmod = r.uniform(0.0, 0.12);
    t.rw = 2 * kPi / r.uniform(0.5, 1.5);
    t.rp = r.uniform(0, 2 * kPi);
    random_harmonics(t, r, 0.04);
    return t;
  };

  {  // mitochondrion-like object with an inner membrane (hole on its middle sections)
    Object m;
    m.name = "m01";
    m.key = mix(opt.seed, 2001);
    colour(m);
    Object best;
    int best_c = 1 << 30;
    for (int attempt = 0; attempt < 80 && best_c > 0; ++attempt) {
      Rng r(mix(m.key, attempt));
      const double half = std::min(0.5 * Z, r.uniform(0.35, 0.5));
      const double zc = std::clamp(zmid + r.uniform(-0.25, 0.25) * Z, half, Z - half);
      Tube t = make_axon_tube(r, r.uniform(0.14, 0.17), zc, 0.3, 0.8);
      t.rmod = 0;
      t.bx = r.uniform(0.5, F - 0.5);
      t.by = r.uniform(0.5, F - 0.5);
      t.zmin = zc - half;
      t.zmax = zc + half;
      t.cap_lo = t.cap_hi = 0.8 * half;
      for (int k = 2; k <= 4; ++k) t.h[k] *= 0.5;
      Tube hole = t;
      hole.r0 = 0.42 * t.r0;
      hole.zmin = zc - 0.55 * half;
      hole.zmax = zc + 0.55 * half;
      hole.cap_lo = hole.cap_hi = 0.5 * half;
      for (int k = 2; k <= 4; ++k) hole.h[k] = 0;
      Object cand = m;
      cand.tubes = {t};
      cand.holes = {hole};
      const int c = conflicts(cand, opt.min_gap);
      if (c < best_c) { best_c = c; best = cand; }
    }
    objs.push_back(best);
    register_bounds(objs.back());
  }

  for (int i = 0; i < A; ++i) {
    Object a;
    a.name = object_name('a', i + 1);
    a.key = mix(opt.seed, 3001 + static_cast<std::uint64_t>(i));
    colour(a);
    Object best;
    int best_c = 1 << 30;
    for (int attempt = 0; attempt < 80 && best_c > 0; ++attempt) {
      Rng r(mix(a.key, attempt));
      const double rad = r.uniform(0.05, 0.115);
      const bool branch = (i == ax_branch1 || i == ax_branch2);
      Tube t = make_axon_tube(r, rad, zmid + r.uniform(-0.1, 0.1) * Z, 0.7, 1.6);
      Object cand = a;
      if (i == ax_bouton) {
        t.bump_r = r.uniform(0.23, 0.27);
        t.bump_z = t.zref + r.uniform(-0.15, 0.15) * Z;
        t.bump_w = r.uniform(0.18, 0.25);
      }
      if (i == ax_end) {
        // Ends with a cap inside the field, at the middle of the stack.
        t.zmax = t.zref + r.uniform(-0.05, 0.05) * Z;
        t.cap_hi = 2.5 * rad;
      }
      if (branch) {
        const double zb = t.zref + r.uniform(-0.2, 0.2) * Z;
        const double ang = r.uniform(0, 2 * kPi);
        Tube trunk = t, b1 = t, b2 = t;
        trunk.zmax = std::min(t.zmax, zb);
        b1.zmin = b2.zmin = zb;
        b1.br_z = b2.br_z = zb;
        b1.br_v = b2.br_v = r.uniform(0.5, 0.8);
        const double D = r.uniform(0.3, 0.45);
        b1.br_D = D;
        b2.br_D = -D;
        b1.br_nx = b2.br_nx = std::cos(ang);
        b1.br_ny = b2.br_ny = std::sin(ang);
        b1.r0 = b2.r0 = std::max(0.05, 0.85 * rad);
        b1.ph[2] += 1.0;
        b2.ph[3] += 2.0;
        cand.tubes = {trunk, b1, b2};
      } else {
        cand.tubes = {t};
      }
      const int c = conflicts(cand, opt.min_gap);
      if (c < best_c) { best_c = c; best = cand; }
    }
    if (best_c == 0 && i % 3 != 2) hug(best, std::max(0.0, opt.min_gap - 0.012));
    objs.push_back(best);
    register_bounds(objs.back());
  }

  // ----- tracing, with gap enforcement against what is already accepted -----
  const double h = std::clamp(0.8 / opt.points_per_micron, 0.002, 0.01);
  Tracer tracer{opt, h};
  std::vector<std::vector<Placed>> placed(N);
  auto violates = [&](const std::vector<Vec2>& r, const Box2& b, int obj, int k, double gap) {
    for (const Placed& p : placed[k]) {
      if (p.obj == obj) continue;
      if (ring_distance(r, b, p.pts, p.box, gap) < gap) return true;
    }
    return false;
  };
  for (int oi = 0; oi < static_cast<int>(objs.size()); ++oi) {
    const Object& o = objs[oi];
    for (int k = 0; k < N; ++k) {
      const Shape sh = shape_at(o, zs[k]);
      if (sh.empty()) continue;
      auto loops = tracer.trace(o, sh, zs[k], k + 1, {}, 0);
      auto any_violation = [&](const std::vector<std::vector<Vec2>>& ls) {
        for (const auto& r : ls)
          if (violates(r, bounding_box(r), oi, k, opt.min_gap)) return true;
        return false;
      };
      if (any_violation(loops)) {
        std::vector<const Placed*> obstacles;
        for (const Placed& p : placed[k])
          if (p.obj != oi) obstacles.push_back(&p);
        for (int attempt = 0; attempt < 4; ++attempt) {
          loops = tracer.trace(o, sh, zs[k], k + 1, obstacles, opt.min_gap + 0.3 * h + 0.002 * (1 + 2 * attempt));
          if (!any_violation(loops)) break;
        }
      }
      for (auto& r : loops) {
        const Box2 b = bounding_box(r);
        if (violates(r, b, oi, k, opt.min_gap)) {
          series.skipped.push_back({"phantom", k + 1, "contour '" + o.name + "' on section " + std::to_string(k + 1),
                                    "could not keep the gap >= min_gap to a neighbour"});
          continue;
        }
        placed[k].push_back({oi, std::move(r), b});
      }
    }
  }
  // Holes whose outer contour was dropped go too.
  for (int k = 0; k < N; ++k) {
    auto& P = placed[k];
    for (std::size_t i = 0; i < P.size();) {
      bool ok = true;
      if (signed_area(P[i].pts) < 0) {
        ok = false;
        for (std::size_t j = 0; j < P.size() && !ok; ++j)
          if (j != i && P[j].obj == P[i].obj && signed_area(P[j].pts) > 0 && point_in_ring(P[i].pts[0], P[j].pts))
            ok = true;
      }
      if (ok) { ++i; continue; }
      series.skipped.push_back({"phantom", k + 1, "contour '" + objs[P[i].obj].name + "' on section " + std::to_string(k + 1),
                                "hole without its outer contour"});
      P.erase(P.begin() + static_cast<std::ptrdiff_t>(i));
    }
  }

  // ----- a gap of one section in axon a02 -----
  if (ax_gap >= 0 && N >= 3) {
    const int oi = 2 + ax_gap;
    std::vector<int> present(N, 0);
    for (int k = 0; k < N; ++k)
      for (const Placed& p : placed[k]) present[k] |= (p.obj == oi);
    int best = -1;
    for (int k = 1; k + 1 < N; ++k)
      if (present[k - 1] && present[k] && present[k + 1] && (best < 0 || std::abs(k - N / 2) < std::abs(best - N / 2)))
        best = k;
    if (best >= 0) {
      auto& P = placed[best];
      P.erase(std::remove_if(P.begin(), P.end(), [oi](const Placed& p) { return p.obj == oi; }), P.end());
      series.warnings.push_back("phantom: '" + objs[oi].name + "' deliberately left untraced on section " +
                                std::to_string(best + 1));
    }
  }

  // ----- final verification: simple contours, gap between different objects -----
  for (int k = 0; k < N; ++k) {
    auto& P = placed[k];
    for (bool changed = true; changed;) {
      changed = false;
      for (std::size_t i = 0; i < P.size() && !changed; ++i) {
        if (!ring_is_simple(P[i].pts)) {
          series.skipped.push_back({"phantom", k + 1, "contour '" + objs[P[i].obj].name + "' on section " + std::to_string(k + 1),
                                    "not a simple polygon"});
          P.erase(P.begin() + static_cast<std::ptrdiff_t>(i));
          changed = true;
          break;
        }
        for (std::size_t j = i + 1; j < P.size(); ++j) {
          if (P[i].obj == P[j].obj) continue;
          if (ring_distance(P[i].pts, P[i].box, P[j].pts, P[j].box, opt.min_gap) < opt.min_gap) {
            const std::size_t drop = P[i].obj > P[j].obj ? i : j;
            series.skipped.push_back({"phantom", k + 1, "contour '" + objs[P[drop].obj].name + "' on section " + std::to_string(k + 1),
                                      "closer than min_gap to another object"});
            P.erase(P.begin() + static_cast<std::ptrdiff_t>(drop));
            changed = true;
            break;
          }
        }
      }
    }
  }

  // ----- deliberate overlaps -----
  if (opt.overlap_pairs > 0) {
    struct Cand { double d; int k; std::size_t i, j; Vec2 pi, pj; };
    std::vector<Cand> cands;
    const double reach = 0.15;
    for (int k = 0; k < N; ++k) {
      const auto& P = placed[k];
      for (std::size_t i = 0; i < P.size(); ++i)
        for (std::size_t j = 0; j < P.size(); ++j) {
          if (P[i].obj >= P[j].obj || box_gap(P[i].box, P[j].box) > reach) continue;
          if (signed_area(P[i].pts) < 0 || signed_area(P[j].pts) < 0) continue;
          // Closest vertex pair (fine at this sampling), i is moved towards j.
          double best = std::numeric_limits<double>::infinity();
          Vec2 bi, bj;
          for (const Vec2& p : P[i].pts)
            for (std::size_t q = 0; q < P[j].pts.size(); ++q) {
              const Vec2 a = P[j].pts[q], b = P[j].pts[(q + 1) % P[j].pts.size()];
              const double d2 = point_segment_d2(p, a, b);
              if (d2 < best) {
                best = d2;
                bi = p;
                const double abx = b.x - a.x, aby = b.y - a.y, L = abx * abx + aby * aby;
                const double t = L > 0 ? std::clamp(((p.x - a.x) * abx + (p.y - a.y) * aby) / L, 0.0, 1.0) : 0.0;
                bj = {a.x + t * abx, a.y + t * aby};
              }
            }
          const double d = std::sqrt(best);
          if (d < reach) {
            cands.push_back({d, k, j, i, bj, bi});         // move the lower-priority one (j) ...
            cands.push_back({d + 1e-9, k, i, j, bi, bj});  // ... or else the other
          }
        }
    }
    std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) {
      return a.d < b.d || (a.d == b.d && (a.k < b.k || (a.k == b.k && (a.i < b.i || (a.i == b.i && a.j < b.j)))));
    });
    std::vector<std::pair<int, int>> used;
    int made = 0;
    for (const Cand& c : cands) {
      if (made >= opt.overlap_pairs) break;
      auto& P = placed[c.k];
      const int oa = P[c.i].obj, ob = P[c.j].obj;
      const std::pair<int, int> key{std::min(oa, ob), std::max(oa, ob)};
      if (std::find(used.begin(), used.end(), key) != used.end()) continue;
      const Vec2 dir = c.pj - c.pi;  // from the moved contour towards the other
      const double dl = std::sqrt(dir.x * dir.x + dir.y * dir.y);
      if (dl <= 0) continue;
      const double m = c.d + opt.overlap_depth;
      const double rho = std::max(0.08, 2.5 * m);
      std::vector<Vec2> moved = P[c.i].pts;
      for (Vec2& p : moved) {
        const double dx = p.x - c.pi.x, dy = p.y - c.pi.y;
        const double s = (dx * dx + dy * dy) / (rho * rho);
        if (s >= 1) continue;
        const double w = (1 - s) * (1 - s) * m / dl;
        p = {round_coord(p.x + w * dir.x), round_coord(p.y + w * dir.y)};
      }
      std::vector<Vec2> clean;
      for (const Vec2& p : moved)
        if (clean.empty() || !(p == clean.back())) clean.push_back(p);
      while (clean.size() > 1 && clean.front() == clean.back()) clean.pop_back();
      if (clean.size() < 12 || !ring_is_simple(clean) || signed_area(clean) <= 0) continue;
      const Box2 nb = bounding_box(clean);
      if (ring_distance(clean, nb, P[c.j].pts, P[c.j].box, 0) > 0) continue;  // must overlap
      bool clash = false;
      for (std::size_t q = 0; q < P.size() && !clash; ++q) {
        if (q == c.i || q == c.j) continue;
        const double d = ring_distance(clean, nb, P[q].pts, P[q].box, opt.min_gap);
        if (P[q].obj == P[c.i].obj ? d == 0 : d < opt.min_gap) clash = true;
      }
      if (clash) continue;
      P[c.i].pts = std::move(clean);
      P[c.i].box = nb;
      used.push_back(key);
      ++made;
      series.warnings.push_back("phantom: deliberate overlap of '" + objs[oa].name + "' into '" + objs[ob].name +
                                "' on section " + std::to_string(c.k + 1));
    }
    if (made < opt.overlap_pairs)
      series.warnings.push_back("phantom: only " + std::to_string(made) + " of " + std::to_string(opt.overlap_pairs) +
                                " requested overlaps could be made");
  }

  // ----- section transforms -----
  std::vector<SectionTransform> tf(N);
  {
    Rng tr(mix(opt.seed, 4001));
    auto affine_at = [&](int k) {
      const double th = tr.sign() * tr.uniform(0.3, 1.0) * kPi / 180, sc = 1 + tr.uniform(-0.003, 0.003);
      const double c = sc * std::cos(th), s = sc * std::sin(th);
      tf[k] = SectionTransform::affine(tr.uniform(-0.2, 0.2), c, -s, tr.uniform(-0.2, 0.2), s, c);
    };
    if (N >= 4) {
      for (double f : {0.15, 0.4, 0.75}) affine_at(std::clamp(static_cast<int>(std::lround(f * (N - 1))), 0, N - 1));
      const int k6 = std::clamp(static_cast<int>(std::lround(0.55 * (N - 1))), 0, N - 1);
      affine_at(k6);
      SectionTransform t = tf[k6];
      t.dim = 6;
      t.a[3] = tr.uniform(0.5, 1.5) * 1e-3;
      t.a[4] = tr.uniform(-1.0, 1.0) * 1e-3;
      t.a[5] = tr.uniform(-1.0, 1.0) * 1e-3;
      t.b[3] = tr.uniform(-1.0, 1.0) * 1e-3;
      t.b[4] = tr.uniform(0.5, 1.5) * 1e-3;
      t.b[5] = tr.uniform(-1.0, 1.0) * 1e-3;
      tf[k6] = t;
    } else {
      affine_at(N / 2);
    }
  }

  for (int k = 0; k < N; ++k) {
    Section& s = series.sections[k];
    for (Placed& p : placed[k]) {
      const Object& o = objs[p.obj];
      Contour c;
      c.name = o.name;
      c.closed = true;
      c.points = std::move(p.pts);
      c.transform = tf[k];
      c.stored_points.reserve(c.points.size());
      for (const Vec2& q : c.points) c.stored_points.push_back(tf[k].forward(q));
      c.border = o.border;
      c.fill = o.fill;
      s.contours.push_back(std::move(c));
    }
  }
  apply_reconstruct_z_rule(series);
  return series;
}

}  // namespace um
