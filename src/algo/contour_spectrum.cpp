#include "algo/contour_spectrum.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <tuple>

#include "algo/detail/kuhn.h"
#include "core/errors.h"
#include "core/parallel.h"

namespace um {
namespace {

struct Accumulator {
  std::vector<double> area, partial, gradient, full;  // full[k]: volume wholly below values from k on
  explicit Accumulator(std::size_t k) : area(k, 0), partial(k, 0), gradient(k, 0), full(k + 1, 0) {}
};

double det(Vec3 a, Vec3 b, Vec3 c) { return dot(a, cross(b, c)); }

}  // namespace

ContourSpectrum compute_contour_spectrum(const ScalarVolume& volume, const ContourSpectrumOptions& options,
                                         Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const int nx = volume.dims[0], ny = volume.dims[1], nz = volume.dims[2];
  if (nx < 2 || ny < 2 || nz < 2 || volume.values.size() != volume.num_samples())
    throw InvalidInput(volume.source, 0, "a volume of fewer than 2 samples along an axis has no cells",
                       "give a volume with at least 2 samples along each axis");
  if (options.samples < 2)
    throw InvalidInput("", 0, "a spectrum needs 2 or more isovalues", "give --samples 2 or more");
  double lo = 0, hi = 0;
  if (options.range) {
    lo = options.range->first;
    hi = options.range->second;
  } else {
    std::tie(lo, hi) = volume.finite_range();
  }
  if (!(hi > lo)) hi = lo + 1;  // a constant field: one step above it
  const std::size_t K = static_cast<std::size_t>(options.samples);
  const double step = (hi - lo) / static_cast<double>(K - 1);
  ContourSpectrum out;
  out.values.resize(K);
  for (std::size_t k = 0; k < K; ++k) out.values[k] = k + 1 == K ? hi : lo + static_cast<double>(k) * step;
  const std::vector<double>& iso = out.values;
  auto first_above = [&](double x) {  // the first k with iso[k] > x
    double g = std::floor((x - lo) / step) + 1;
    std::size_t k = g <= 0 ? 0 : g >= static_cast<double>(K) ? K : static_cast<std::size_t>(g);
    while (k > 0 && iso[k - 1] > x) --k;
    while (k < K && iso[k] <= x) ++k;
    return k;
  };

  const Vec3 h = volume.spacing;
  const double cube_volume = h.x * h.y * h.z;
  progress.begin_stage("contour spectrum", 1.0);
  std::vector<Accumulator> layers(static_cast<std::size_t>(nz - 1), Accumulator(0));
  parallel_for(layers.size(), options.threads, [&](std::size_t kk) {
    progress.throw_if_cancelled();
    const int k = static_cast<int>(kk);
    Accumulator acc(K);
    float f[8];
    Vec3 p[8];
    for (int c = 0; c < 8; ++c) p[c] = {(c & 1) * h.x, ((c >> 1) & 1) * h.y, ((c >> 2) & 1) * h.z};
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        bool finite = true;
        float cmin = 0, cmax = 0;
        for (int c = 0; c < 8; ++c) {
          f[c] = volume.at(i + (c & 1), j + ((c >> 1) & 1), k + ((c >> 2) & 1));
          finite = finite && std::isfinite(f[c]);
          cmin = c ? std::min(cmin, f[c]) : f[c];
          cmax = c ? std::max(cmax, f[c]) : f[c];
        }
        if (!finite) continue;
        const std::size_t c_lo = first_above(cmin), c_hi = first_above(cmax);
        if (c_lo == c_hi) {  // no isovalue inside the cube's range
          acc.full[c_lo] += cube_volume;
          continue;
        }
        for (const auto& tet : detail::kKuhnTets) {
          int s[4] = {tet[0], tet[1], tet[2], tet[3]};
          std::sort(s, s + 4, [&](int a, int b) { return f[a] < f[b]; });
          const double f0 = f[s[0]], f3 = f[s[3]];
          const Vec3 e1 = p[tet[1]] - p[tet[0]], e2 = p[tet[2]] - p[tet[0]], e3 = p[tet[3]] - p[tet[0]];
          const double d = det(e1, e2, e3);
          const double vt = std::abs(d) / 6;
          const std::size_t t_lo = first_above(f0), t_hi = first_above(f3);
          acc.full[t_hi] += vt;
          if (t_lo == t_hi) continue;
          const Vec3 g = (1.0 / d) * ((f[tet[1]] - f[tet[0]]) * cross(e2, e3) + (f[tet[2]] - f[tet[0]]) * cross(e3, e1) +
                                      (f[tet[3]] - f[tet[0]]) * cross(e1, e2));
          const double grad = norm(g);
          for (std::size_t q = t_lo; q < t_hi; ++q) {
            const double v = iso[q];
            int in[4], outv[4], ni = 0, no = 0;
            for (int c : s) (f[c] < v ? in[ni++] : outv[no++]) = c;
            auto at = [&](int a, int b) {  // the crossing on edge ab
              const double t = (v - f[a]) / (static_cast<double>(f[b]) - f[a]);
              return p[a] + t * (p[b] - p[a]);
            };
            double area = 0, below = 0;
            if (ni == 1) {
              const int a = in[0];
              const Vec3 x = at(a, outv[0]), y = at(a, outv[1]), z = at(a, outv[2]);
              area = 0.5 * norm(cross(y - x, z - x));
              below = std::abs(det(x - p[a], y - p[a], z - p[a])) / 6;
            } else if (ni == 3) {
              const int dv = outv[0];
              const Vec3 x = at(dv, in[0]), y = at(dv, in[1]), z = at(dv, in[2]);
              area = 0.5 * norm(cross(y - x, z - x));
              below = vt - std::abs(det(x - p[dv], y - p[dv], z - p[dv])) / 6;
            } else {
              // {f < v} is a convex wedge a, b, Pac, Pad, Pbd, Pbc: a fan of tetrahedra from a.
              const int a = in[0], b = in[1], c = outv[0], dd = outv[1];
              const Vec3 pac = at(a, c), pad = at(a, dd), pbd = at(b, dd), pbc = at(b, c);
              area = 0.5 * norm(cross(pbd - pac, pbc - pad));
              const Vec3 o = p[a];
              below = (std::abs(det(p[b] - o, pbc - o, pbd - o)) + std::abs(det(pac - o, pad - o, pbd - o)) +
                       std::abs(det(pac - o, pbd - o, pbc - o))) /
                      6;
            }
            acc.area[q] += area;
            acc.partial[q] += below;
            acc.gradient[q] += grad * area;
          }
        }
      }
    layers[kk] = std::move(acc);
  }, progress);

  out.area.assign(K, 0);
  out.volume.assign(K, 0);
  out.gradient.assign(K, 0);
  std::vector<double> full(K + 1, 0);
  for (const Accumulator& a : layers) {  // in layer order: the sums do not depend on the threads
    for (std::size_t q = 0; q < K; ++q) {
      out.area[q] += a.area[q];
      out.volume[q] += a.partial[q];
      out.gradient[q] += a.gradient[q];
    }
    for (std::size_t q = 0; q <= K; ++q) full[q] += a.full[q];
  }
  double wholly_below = 0;
  for (std::size_t q = 0; q < K; ++q) {
    wholly_below += full[q];
    out.volume[q] += wholly_below;
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace um
