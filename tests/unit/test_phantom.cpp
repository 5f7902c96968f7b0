#include "test_support.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "algo/phantom.h"
#include "core/errors.h"

// Property tests of the synthetic neuropil phantom. Every geometric check here is computed
// independently of the generator (brute-force segment tests).

namespace {

using um::Contour;
using um::PhantomOptions;
using um::Series;
using um::Vec2;

double orient(Vec2 a, Vec2 b, Vec2 c) { return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x); }

bool within(Vec2 a, Vec2 b, Vec2 p) {
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}

bool cross(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  const double o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (((o1 > 0) != (o2 > 0)) && o1 != 0 && o2 != 0 && ((o3 > 0) != (o4 > 0)) && o3 != 0 && o4 != 0) return true;
  return (o1 == 0 && within(a, b, c)) || (o2 == 0 && within(a, b, d)) || (o3 == 0 && within(c, d, a)) ||
         (o4 == 0 && within(c, d, b));
}

double pseg(Vec2 p, Vec2 a, Vec2 b) {
  const double dx = b.x - a.x, dy = b.y - a.y, L = dx * dx + dy * dy;
  double t = L > 0 ? ((p.x - a.x) * dx + (p.y - a.y) * dy) / L : 0;
  t = std::max(0.0, std::min(1.0, t));
  return std::hypot(a.x + t * dx - p.x, a.y + t * dy - p.y);
}

double segdist(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  if (cross(a, b, c, d)) return 0;
  return std::min(std::min(pseg(a, c, d), pseg(b, c, d)), std::min(pseg(c, a, b), pseg(d, a, b)));
}

bool inside(Vec2 p, const std::vector<Vec2>& r) {
  bool in = false;
  for (std::size_t i = 0, j = r.size() - 1; i < r.size(); j = i++)
    if ((r[i].y > p.y) != (r[j].y > p.y) && p.x < r[j].x + (p.y - r[j].y) * (r[i].x - r[j].x) / (r[i].y - r[j].y))
      in = !in;
  return in;
}

bool simple(const std::vector<Vec2>& r) {
  const std::size_t n = r.size();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      const bool adj = j == i + 1 || (i == 0 && j == n - 1);
      if (adj) continue;
      if (cross(r[i], r[(i + 1) % n], r[j], r[(j + 1) % n])) return false;
    }
  // Adjacent edges must not fold back onto each other.
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 a = r[i], b = r[(i + 1) % n], c = r[(i + 2) % n];
    if (orient(a, b, c) == 0 && (a.x - b.x) * (c.x - b.x) + (a.y - b.y) * (c.y - b.y) > 0) return false;
  }
  return true;
}

struct Box {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
};
Box box(const std::vector<Vec2>& r) {
  Box b;
  for (const Vec2& p : r) {
    b.x0 = std::min(b.x0, p.x); b.y0 = std::min(b.y0, p.y);
    b.x1 = std::max(b.x1, p.x); b.y1 = std::max(b.y1, p.y);
  }
  return b;
}
double boxgap(const Box& a, const Box& b) {
  const double dx = std::max(0.0, std::max(a.x0 - b.x1, b.x0 - a.x1));
  const double dy = std::max(0.0, std::max(a.y0 - b.y1, b.y0 - a.y1));
  return std::hypot(dx, dy);
}

/// Distance between two contour outlines, 0 when they cross or one holds the other; returns
/// the box gap when that already exceeds `limit`.
double contour_distance(const std::vector<Vec2>& A, const std::vector<Vec2>& B, double limit) {
  const double bg = boxgap(box(A), box(B));
  if (bg > limit) return bg;
  double best = 1e300;
  for (std::size_t i = 0; i < A.size(); ++i)
    for (std::size_t j = 0; j < B.size(); ++j) {
      best = std::min(best, segdist(A[i], A[(i + 1) % A.size()], B[j], B[(j + 1) % B.size()]));
      if (best == 0) return 0;
    }
  if (inside(A[0], B) || inside(B[0], A)) return 0;
  return best;
}

double area(const std::vector<Vec2>& r) {
  double s = 0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    const Vec2 a = r[i], b = r[(i + 1) % r.size()];
    s += a.x * b.y - b.x * a.y;
  }
  return 0.5 * s;
}

PhantomOptions varied(int seed) {
  PhantomOptions o;
  o.seed = static_cast<std::uint64_t>(seed);
  o.sections = 40 + 10 * (seed % 3);
  o.axons = 5 + seed % 5;
  o.dendrite_spines = 3 + seed % 5;
  o.points_per_micron = (seed % 3 == 0) ? 80 : (seed % 3 == 1 ? 120 : 150);
  o.min_gap = (seed % 4 == 0) ? 0.03 : 0.02;
  o.xy_noise = (seed % 2) ? 0.003 : 0.005;
  return o;
}

std::map<std::string, int> outer_counts(const um::Section& s) {
  std::map<std::string, int> m;
  for (const Contour& c : s.contours)
    if (area(c.points) > 0) ++m[c.name];
  return m;
}

int count(const std::map<std::string, int>& m, const std::string& k) {
  auto it = m.find(k);
  return it == m.end() ? 0 : it->second;
}

void expect_same(const Series& a, const Series& b) {
  ASSERT_EQ(a.sections.size(), b.sections.size());
  EXPECT_EQ(a.warnings, b.warnings);
  for (std::size_t k = 0; k < a.sections.size(); ++k) {
    const auto& s = a.sections[k];
    const auto& t = b.sections[k];
    EXPECT_EQ(s.index, t.index);
    EXPECT_EQ(s.z, t.z);
    EXPECT_EQ(s.thickness, t.thickness);
    ASSERT_EQ(s.contours.size(), t.contours.size()) << "section " << s.index;
    for (std::size_t i = 0; i < s.contours.size(); ++i) {
      const Contour& c = s.contours[i];
      const Contour& d = t.contours[i];
      EXPECT_EQ(c.name, d.name);
      EXPECT_TRUE(c.points == d.points) << c.name << " on section " << s.index;
      EXPECT_TRUE(c.stored_points == d.stored_points);
      EXPECT_TRUE(c.transform == d.transform);
      EXPECT_TRUE(c.border == d.border && c.fill == d.fill);
    }
  }
}

}  // namespace

TEST(Phantom, DefaultMetadata) {
  const Series s = um::generate_phantom(PhantomOptions{});
  EXPECT_EQ(s.name, "phantom");
  EXPECT_EQ(s.units, "microns");
  EXPECT_EQ(s.format, "phantom");
  EXPECT_FALSE(s.z_rule.empty());
  ASSERT_EQ(s.sections.size(), 60u);
  std::set<std::string> names;
  for (const auto& sec : s.sections)
    for (const Contour& c : sec.contours) names.insert(c.name);
  EXPECT_TRUE(names.count("d01"));
  EXPECT_TRUE(names.count("m01"));
  for (int i = 1; i <= 8; ++i) EXPECT_TRUE(names.count(std::string(i < 10 ? "a0" : "a") + std::to_string(i))) << i;
  // Distinct colours per object.
  std::map<std::string, um::Color> col;
  for (const auto& sec : s.sections)
    for (const Contour& c : sec.contours) {
      auto it = col.find(c.name);
      if (it == col.end()) {
        col[c.name] = c.border;
      } else {
        EXPECT_TRUE(it->second == c.border);
      }
    }
  for (auto i = col.begin(); i != col.end(); ++i)
    for (auto j = std::next(i); j != col.end(); ++j) EXPECT_FALSE(i->second == j->second) << i->first << " " << j->first;
}

TEST(Phantom, DeterministicBitForBit) {
  for (int seed = 1; seed <= 6; ++seed) {
    const PhantomOptions o = varied(seed);
    const Series a = um::generate_phantom(o);
    const Series b = um::generate_phantom(o);
    expect_same(a, b);
  }
  // Different seeds give different phantoms.
  PhantomOptions o1, o2;
  o2.seed = 2;
  const Series a = um::generate_phantom(o1), b = um::generate_phantom(o2);
  EXPECT_FALSE(a.sections[30].contours.size() == b.sections[30].contours.size() &&
               a.sections[30].contours[0].points == b.sections[30].contours[0].points);
}

TEST(Phantom, PropertiesOverManySeeds) {
  for (int seed = 1; seed <= 20; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    const PhantomOptions o = varied(seed);
    const Series s = um::generate_phantom(o);
    ASSERT_EQ(static_cast<int>(s.sections.size()), o.sections);
    const double F = o.field_size;
    double smallest_gap = 1e300;
    bool dim3 = false, dim6 = false, hole = false;
    for (std::size_t k = 0; k < s.sections.size(); ++k) {
      const auto& sec = s.sections[k];
      EXPECT_EQ(sec.index, static_cast<int>(k) + 1);
      EXPECT_GE(sec.thickness, o.section_thickness * 0.9 - 1e-12);
      EXPECT_LE(sec.thickness, o.section_thickness * 1.1 + 1e-12);
      if (k > 0) {
        EXPECT_GT(sec.z, s.sections[k - 1].z);
      }
      for (std::size_t i = 0; i < sec.contours.size(); ++i) {
        const Contour& c = sec.contours[i];
        SCOPED_TRACE(c.name + " on section " + std::to_string(sec.index));
        EXPECT_TRUE(c.closed);
        ASSERT_GE(c.points.size(), 12u);
        for (std::size_t p = 0; p < c.points.size(); ++p) {
          EXPECT_FALSE(c.points[p] == c.points[(p + 1) % c.points.size()]);
          EXPECT_GE(c.points[p].x, -1e-9);
          EXPECT_LE(c.points[p].x, F + 1e-9);
          EXPECT_GE(c.points[p].y, -1e-9);
          EXPECT_LE(c.points[p].y, F + 1e-9);
        }
        EXPECT_TRUE(simple(c.points));
        // Holes: clockwise, inside an outer contour of the same object.
        if (area(c.points) < 0) {
          hole = true;
          bool held = false;
          for (const Contour& d : sec.contours) {
            if (d.name != c.name || area(d.points) <= 0) continue;
            bool all = true;
            for (const Vec2& p : c.points) all = all && inside(p, d.points);
            double edge = 1e300;  // the outlines must not touch
            for (std::size_t a = 0; a < c.points.size(); ++a)
              for (std::size_t b = 0; b < d.points.size(); ++b)
                edge = std::min(edge, segdist(c.points[a], c.points[(a + 1) % c.points.size()], d.points[b],
                                              d.points[(b + 1) % d.points.size()]));
            if (all && edge > 0) held = true;
          }
          EXPECT_TRUE(held) << "hole not inside its outer contour";
        }
        // Transforms.
        ASSERT_EQ(c.stored_points.size(), c.points.size());
        if (c.transform.dim == 3 && !c.transform.is_identity()) dim3 = true;
        if (c.transform.dim == 6 && !c.transform.is_affine()) dim6 = true;
        for (std::size_t p = 0; p < c.points.size(); ++p) {
          const Vec2 f = c.transform.forward(c.points[p]);
          EXPECT_TRUE(f == c.stored_points[p]);
          const Vec2 back = c.transform.inverse(c.stored_points[p]);
          const double scale = 1 + std::abs(c.points[p].x) + std::abs(c.points[p].y);
          EXPECT_LE(std::abs(back.x - c.points[p].x) + std::abs(back.y - c.points[p].y), 1e-12 * scale);
        }
        // Gaps to other objects.
        for (std::size_t j = i + 1; j < sec.contours.size(); ++j) {
          const Contour& d = sec.contours[j];
          if (d.name == c.name) continue;
          const double dist = contour_distance(c.points, d.points, 0.2);
          smallest_gap = std::min(smallest_gap, dist);
          EXPECT_GE(dist, o.min_gap) << "vs " << d.name;
        }
      }
    }
    EXPECT_TRUE(dim3);
    EXPECT_TRUE(dim6);
    EXPECT_TRUE(hole) << "no hollow object";
    // Tight packing: some objects pass within tens of nanometres.
    EXPECT_LT(smallest_gap, o.min_gap + 0.05);

    // Topology events.
    std::vector<std::map<std::string, int>> counts;
    std::set<std::string> names;
    for (const auto& sec : s.sections) {
      counts.push_back(outer_counts(sec));
      for (const auto& kv : counts.back()) names.insert(kv.first);
    }
    const int N = static_cast<int>(counts.size());
    bool dendrite_branch = false, axon_branch = false, ends_inside = false, gap = false;
    for (int k = 1; k < N; ++k) {
      const int a = count(counts[k - 1], "d01"), b = count(counts[k], "d01");
      if ((a == 1 && b >= 2) || (a >= 2 && b == 1)) dendrite_branch = true;
      for (const std::string& n : names) {
        if (n[0] != 'a') continue;
        const int p = count(counts[k - 1], n), q = count(counts[k], n);
        if ((p == 1 && q == 2) || (p == 2 && q == 1)) axon_branch = true;
      }
    }
    for (const std::string& n : names) {
      int first = -1, last = -1;
      for (int k = 0; k < N; ++k)
        if (count(counts[k], n)) { if (first < 0) first = k; last = k; }
      for (int k = first + 1; k < last; ++k)
        if (!count(counts[k], n) && count(counts[k - 1], n) && count(counts[k + 1], n)) gap = true;
      if (last >= 0 && last < N - 1) {
        bool away = true;
        for (const Contour& c : s.sections[last].contours) {
          if (c.name != n) continue;
          const Box b = box(c.points);
          away = away && b.x0 > 0.1 && b.y0 > 0.1 && b.x1 < F - 0.1 && b.y1 < F - 0.1;
        }
        if (away) ends_inside = true;
      }
    }
    EXPECT_TRUE(dendrite_branch) << "no section shows the shaft and a separate spine profile";
    EXPECT_TRUE(axon_branch) << "no axon splits into two contours";
    EXPECT_TRUE(ends_inside) << "no object ends inside the volume";
    EXPECT_TRUE(gap) << "no object is missing on one section";
  }
}

TEST(Phantom, DendriteShowsSpineHeadsAsSeparateProfiles) {
  const Series s = um::generate_phantom(PhantomOptions{});
  int sections_with_heads = 0;
  for (const auto& sec : s.sections) {
    std::vector<double> areas;
    for (const Contour& c : sec.contours)
      if (c.name == "d01" && area(c.points) > 0) areas.push_back(area(c.points));
    if (areas.size() >= 2) {
      std::sort(areas.begin(), areas.end());
      // The shaft (0.5-0.8 um across) is much larger than a head (0.3-0.5 um) or a neck piece.
      EXPECT_GT(areas.back(), 0.15);
      EXPECT_LT(areas[areas.size() - 2], 0.2);
      ++sections_with_heads;
    }
  }
  EXPECT_GE(sections_with_heads, 3);
}

TEST(Phantom, OverlapPairsMakeOverlaps) {
  for (int seed = 1; seed <= 8; ++seed) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    PhantomOptions o = varied(seed);
    o.overlap_pairs = 3;
    const Series s = um::generate_phantom(o);
    std::set<std::pair<std::string, std::string>> pairs;
    for (const auto& sec : s.sections)
      for (std::size_t i = 0; i < sec.contours.size(); ++i)
        for (std::size_t j = i + 1; j < sec.contours.size(); ++j) {
          const Contour& c = sec.contours[i];
          const Contour& d = sec.contours[j];
          if (c.name == d.name) continue;
          if (contour_distance(c.points, d.points, 0) == 0)
            pairs.insert({std::min(c.name, d.name), std::max(c.name, d.name)});
        }
    EXPECT_EQ(pairs.size(), 3u);
    // Contours stay simple after the deformation.
    for (const auto& sec : s.sections)
      for (const Contour& c : sec.contours) EXPECT_TRUE(simple(c.points));
  }
  // Without the option there is none (checked for the gap in PropertiesOverManySeeds too).
  const Series s = um::generate_phantom(PhantomOptions{});
  for (const std::string& w : s.warnings) EXPECT_EQ(w.find("overlap"), std::string::npos) << w;
}

TEST(Phantom, DefaultHasEnoughContours) {
  const Series s = um::generate_phantom(PhantomOptions{});
  std::size_t contours = 0;
  for (const auto& x : s.sections) contours += x.contours.size();
  EXPECT_GT(contours, 300u);
}

TEST(Phantom, RejectsBadOptions) {
  PhantomOptions o;
  o.sections = 0;
  EXPECT_THROW(um::generate_phantom(o), um::Error);
  o = PhantomOptions{};
  o.min_gap = -1;
  EXPECT_THROW(um::generate_phantom(o), um::Error);
}
