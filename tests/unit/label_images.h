#pragma once
// Random label images traced as pixel-boundary rings, for tests of label volumes: Voronoi cells
// of random seeds with pixels flipped to a neighbour's label (staircases, saddles, one-pixel
// necks and islands), each a section; stacked, the same cells with other flips (a volume).
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "io/label_polygons.h"
#include "model/series.h"

namespace um::test {

/// One section (index 1) of an n x n label image with `labels` cells, pixels `pixel` wide;
/// contours named label_K, source lines from 10. flip_seed != 0: the same cells, other flips.
inline Series label_image_section(unsigned seed, int n, int labels, double pixel, unsigned flip_seed = 0) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, n);
  std::vector<Vec2> seeds;
  for (int k = 0; k < labels; ++k) seeds.push_back({u(rng), u(rng)});
  std::vector<std::uint64_t> img(static_cast<std::size_t>(n * n));
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      int best = 0;
      for (int k = 1; k < labels; ++k)
        if (std::hypot(seeds[k].x - i - 0.5, seeds[k].y - j - 0.5) < std::hypot(seeds[best].x - i - 0.5, seeds[best].y - j - 0.5)) best = k;
      img[static_cast<std::size_t>(j * n + i)] = static_cast<std::uint64_t>(best + 1);
    }
  if (flip_seed) rng.seed(flip_seed);
  std::uniform_int_distribution<int> pick(1, n - 2);
  for (int flips = 0; flips < n * n / 12; ++flips) {
    const int i = pick(rng), j = pick(rng);
    img[static_cast<std::size_t>(j * n + i)] = img[static_cast<std::size_t>(j * n + i + 1)];
  }
  std::vector<io::LabelRing> rings;
  io::trace_label_boundaries(img.data(), n, n, true, rings);
  Series s;
  Section sec;
  sec.index = 1;
  int line = 10;
  for (const io::LabelRing& r : rings) {
    Contour c;
    c.name = "label_" + std::to_string(r.label);
    for (const Vec2& v : r.ring) c.points.push_back({pixel * v.x, pixel * v.y});
    c.source_line = line++;
    sec.contours.push_back(c);
  }
  s.sections.push_back(sec);
  apply_reconstruct_z_rule(s);
  return s;
}

/// `sections` slices of the same cells (other flips on each), sections 1.25 pixels thick.
inline Series label_image_stack(unsigned seed, int sections, int n, int labels, double pixel) {
  Series s;
  for (int k = 0; k < sections; ++k) {
    Series one = label_image_section(seed, n, labels, pixel, 1000 * seed + static_cast<unsigned>(k) + 1);
    Section sec = one.sections.front();
    sec.index = k;
    sec.thickness = 1.25 * pixel;
    s.sections.push_back(sec);
  }
  apply_reconstruct_z_rule(s);
  return s;
}

}  // namespace um::test
