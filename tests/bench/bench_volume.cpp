// Volume benchmark (issue 10): the signed distance volume of a ~200k-triangle forest on a 256^3
// grid against VTK's vtkImplicitPolyDataDistance (the route a VTK/ParaView user takes), the
// isosurface of that volume and of a 512^3 one against VTK's vtkFlyingEdges3D and
// vtkContourFilter, each surface certified by our own certificate, and the contour tree and the
// contour spectrum of the 256^3 field. Times are wall clock; ours on both cores, VTK's filters
// as a user calls them (vtkImplicitPolyDataDistance is single-threaded; flying edges uses VTK's
// SMP backend, sequential in Debian's build).
//
// usage: bench_volume [--size N] [--vtk-every K] [--no-512]
//   --size N       grid samples along each axis: a cube around the forest (default 256)
//   --vtk-every K  VTK's distance on every K-th z slice only, projected to the grid (default 16)
//
// The forest: the phantom generator (algo/phantom.h) with 14 axons over 90 sections,
// reconstructed object by object (each certified); about 200k triangles.
#include <sys/resource.h>
#include <vtkCellArray.h>
#include <vtkContourFilter.h>
#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkImplicitPolyDataDistance.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "algo/contour_spectrum.h"
#include "algo/contour_tree.h"
#include "algo/isosurface.h"
#include "algo/phantom.h"
#include "algo/sdf.h"
#include "algo/verify.h"
#include "ops/reconstruct.h"

using namespace um;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

long peak_rss_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024;
}

vtkSmartPointer<vtkPolyData> to_vtk(const std::vector<NamedMesh>& meshes) {
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetDataTypeToDouble();
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  for (const NamedMesh& m : meshes) {
    const vtkIdType base = pts->GetNumberOfPoints();
    for (const Vec3& p : m.mesh.positions()) pts->InsertNextPoint(p.x, p.y, p.z);
    for (const auto& t : m.mesh.triangles()) {
      const vtkIdType ids[3] = {base + t[0], base + t[1], base + t[2]};
      polys->InsertNextCell(3, ids);
    }
  }
  auto pd = vtkSmartPointer<vtkPolyData>::New();
  pd->SetPoints(pts);
  pd->SetPolys(polys);
  return pd;
}

vtkSmartPointer<vtkImageData> to_vtk(const ScalarVolume& v) {
  auto img = vtkSmartPointer<vtkImageData>::New();
  img->SetDimensions(v.dims[0], v.dims[1], v.dims[2]);
  img->SetOrigin(v.origin.x, v.origin.y, v.origin.z);
  img->SetSpacing(v.spacing.x, v.spacing.y, v.spacing.z);
  auto a = vtkSmartPointer<vtkFloatArray>::New();
  a->SetNumberOfTuples(static_cast<vtkIdType>(v.num_samples()));
  std::memcpy(a->GetPointer(0), v.values.data(), v.num_samples() * sizeof(float));
  a->SetName("distance");
  img->GetPointData()->SetScalars(a);
  return img;
}

SurfaceMesh from_vtk(vtkPolyData* pd) {
  SurfaceMesh m;
  for (vtkIdType i = 0; i < pd->GetNumberOfPoints(); ++i) {
    double p[3];
    pd->GetPoint(i, p);
    m.add_vertex({p[0], p[1], p[2]});
  }
  vtkCellArray* polys = pd->GetPolys();
  polys->InitTraversal();
  vtkIdType n;
  const vtkIdType* ids;
  while (polys->GetNextCell(n, ids))
    if (n == 3 && ids[0] != ids[1] && ids[1] != ids[2] && ids[0] != ids[2])
      m.add_triangle(static_cast<std::uint32_t>(ids[0]), static_cast<std::uint32_t>(ids[1]),
                     static_cast<std::uint32_t>(ids[2]));
  return m;
}

void print_certificate(const char* who, const SurfaceMesh& m) {
  Progress p;
  const MeshCertificate c = certify_mesh(m, p);
  std::printf("  %-28s %9zu triangles: %s (boundary edges %zu, non-manifold edges %zu, self-intersecting pairs %zu, "
              "degenerate %zu, outward %s)\n",
              who, c.triangles, c.ok() ? "certified" : "NOT certified", c.boundary_edges, c.non_manifold_edges,
              c.self_intersecting_pairs, c.degenerate_triangles, c.oriented_outward ? "yes" : "no");
  if (!c.problems.empty()) std::printf("    first problem: %s\n", c.problems.front().c_str());
}

/// The 2x finer volume by trilinear interpolation (a realistic 512^3 field from the 256^3 SDF).
ScalarVolume refined(const ScalarVolume& v) {
  ScalarVolume r;
  r.dims = {2 * v.dims[0] - 1, 2 * v.dims[1] - 1, 2 * v.dims[2] - 1};
  r.origin = v.origin;
  r.spacing = 0.5 * v.spacing;
  r.values.resize(r.num_samples());
  for (int k = 0; k < r.dims[2]; ++k)
    for (int j = 0; j < r.dims[1]; ++j)
      for (int i = 0; i < r.dims[0]; ++i) {
        const int i0 = i / 2, j0 = j / 2, k0 = k / 2, i1 = i0 + (i & 1), j1 = j0 + (j & 1), k1 = k0 + (k & 1);
        r.values[r.index(i, j, k)] = 0.125f * (v.at(i0, j0, k0) + v.at(i1, j0, k0) + v.at(i0, j1, k0) + v.at(i1, j1, k0) +
                                               v.at(i0, j0, k1) + v.at(i1, j0, k1) + v.at(i0, j1, k1) + v.at(i1, j1, k1));
      }
  return r;
}

void isosurface_round(const ScalarVolume& v, const char* label, bool certify) {
  Progress p;
  double best = 1e9;
  Isosurface ours;
  for (int run = 0; run < 3; ++run) {
    const double t = now();
    ours = extract_isosurface(v, {}, p);
    best = std::min(best, now() - t);
  }
  const auto img = to_vtk(v);
  double fe_best = 1e9, cf_best = 1e9;
  vtkSmartPointer<vtkPolyData> fe_out, cf_out;
  for (int run = 0; run < 3; ++run) {
    auto fe = vtkSmartPointer<vtkFlyingEdges3D>::New();
    fe->SetInputData(img);
    fe->SetValue(0, 0.0);
    fe->ComputeNormalsOff();
    fe->ComputeGradientsOff();
    fe->ComputeScalarsOff();
    double t = now();
    fe->Update();
    fe_best = std::min(fe_best, now() - t);
    fe_out = fe->GetOutput();
    auto cf = vtkSmartPointer<vtkContourFilter>::New();
    cf->SetInputData(img);
    cf->SetValue(0, 0.0);
    cf->ComputeNormalsOff();
    cf->ComputeScalarsOff();
    t = now();
    cf->Update();
    cf_best = std::min(cf_best, now() - t);
    cf_out = cf->GetOutput();
  }
  std::printf("isosurface at 0 of the %s volume (%d x %d x %d): best of 3 runs\n", label, v.dims[0], v.dims[1], v.dims[2]);
  std::printf("  ours (marching tetrahedra, closed)  %7.3f s  %9zu triangles, area %.4f, volume %.5f\n", best,
              ours.mesh.num_triangles(), ours.area, ours.volume);
  std::printf("  VTK vtkFlyingEdges3D                %7.3f s  %9lld triangles   ratio VTK/ours %.2f\n", fe_best,
              static_cast<long long>(fe_out->GetNumberOfPolys()), fe_best / best);
  std::printf("  VTK vtkContourFilter                %7.3f s  %9lld triangles   ratio VTK/ours %.2f\n", cf_best,
              static_cast<long long>(cf_out->GetNumberOfPolys()), cf_best / best);
  if (certify) {
    print_certificate("ours", ours.mesh);
    print_certificate("vtkFlyingEdges3D", from_vtk(fe_out));
  }
  std::printf("  peak memory so far %ld MB\n", peak_rss_mb());
}

}  // namespace

int main(int argc, char** argv) {
  int size = 256, vtk_every = 16;
  bool do_512 = true;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--size") && i + 1 < argc) size = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--vtk-every") && i + 1 < argc) vtk_every = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--no-512")) do_512 = false;
    else {
      std::fprintf(stderr, "usage: bench_volume [--size N] [--vtk-every K] [--no-512]\n");
      return 2;
    }
  }
  // The forest.
  double t = now();
  PhantomOptions po;
  po.sections = 90;
  po.axons = 14;
  const Series series = generate_phantom(po);
  Progress progress;
  const ops::ReconstructResult rec = ops::reconstruct(series, ops::ReconstructOptions{}, progress);
  std::vector<NamedMesh> meshes;
  std::size_t triangles = 0;
  Box3 bounds;
  for (const auto& o : rec.objects)
    if (o.certified()) {
      meshes.push_back({o.name, o.tiled.mesh});
      triangles += o.tiled.mesh.num_triangles();
      for (const Vec3& p : o.tiled.mesh.positions()) bounds.extend(p);
    }
  std::printf("forest: phantom, %zu certified objects, %zu triangles (made in %.1f s)\n", meshes.size(), triangles,
              now() - t);

  // SDF on a grid of `size` samples along the longest axis.
  const double longest = std::max({bounds.hi.x - bounds.lo.x, bounds.hi.y - bounds.lo.y, bounds.hi.z - bounds.lo.z});
  // A cube of size^3 samples around the forest (the 256^3), 2 % margin.
  SdfOptions so;
  const double side = longest * 1.04;
  so.spacing = side / (size - 1);
  const Vec3 centre = 0.5 * (bounds.lo + bounds.hi), half{0.5 * side, 0.5 * side, 0.5 * side};
  Box3 cube;
  cube.extend(centre - half);
  cube.extend(centre + half + Vec3{1e-9 * side, 1e-9 * side, 1e-9 * side});
  so.box = cube;
  t = now();
  const SdfResult sdf = signed_distance_volume(meshes, so, progress);
  const double ours_s = now() - t;
  const ScalarVolume& v = sdf.volume;
  std::printf("signed distance, %d x %d x %d = %zu samples (spacing %.5f um)\n", v.dims[0], v.dims[1], v.dims[2],
              v.num_samples(), so.spacing);
  std::printf("  ours (exact, both cores)            %8.2f s  (index %.2f, inside test %.2f, distances %.2f) %.3f us/sample\n",
              ours_s, sdf.seconds_index, sdf.seconds_sign, sdf.seconds_distance, ours_s / v.num_samples() * 1e6);
  {
    auto f = vtkSmartPointer<vtkImplicitPolyDataDistance>::New();
    t = now();
    f->SetInput(to_vtk(meshes));
    const double setup = now() - t;
    std::size_t n = 0, sign_disagree = 0;
    double max_diff = 0;
    t = now();
    for (int k = 0; k < v.dims[2]; k += vtk_every)
      for (int j = 0; j < v.dims[1]; ++j)
        for (int i = 0; i < v.dims[0]; ++i) {
          const Vec3 q = v.point(i, j, k);
          double x[3] = {q.x, q.y, q.z};
          const double d = f->EvaluateFunction(x);
          const float o = v.at(i, j, k);
          max_diff = std::max(max_diff, std::abs(std::abs(d) - std::abs(o)));
          if (std::abs(o) > 1e-4 * so.spacing && (d < 0) != (o < 0)) ++sign_disagree;
          ++n;
        }
    const double vtk_s = now() - t;
    const double per = vtk_s / n;
    const double projected = setup + per * v.num_samples();
    std::printf("  VTK vtkImplicitPolyDataDistance     %8.2f s on every %d-th slice (%zu samples, %.3f us/sample), "
                "projected %.1f s for the grid: ratio VTK/ours %.1f\n",
                vtk_s, vtk_every, n, per * 1e6, projected, projected / ours_s);
    std::printf("  on those samples: largest |distance| difference %.3g um; sign disagrees on %zu (%.3f %%)\n", max_diff,
                sign_disagree, 100.0 * sign_disagree / n);
  }
  std::printf("  peak memory so far %ld MB\n", peak_rss_mb());

  isosurface_round(v, "SDF", true);

  t = now();
  const ContourTree tree = compute_contour_tree(v, {}, progress);
  std::size_t kinds[5] = {0, 0, 0, 0, 0};
  for (const auto& nd : tree.nodes) ++kinds[static_cast<int>(nd.kind)];
  std::printf("contour tree of the SDF: %.2f s, %zu nodes (%zu minima, %zu maxima, %zu joins, %zu splits, %zu saddles); "
              "peak memory so far %ld MB\n",
              now() - t, tree.nodes.size(), kinds[0], kinds[1], kinds[2], kinds[3], kinds[4], peak_rss_mb());
  t = now();
  ContourSpectrumOptions co;
  const ContourSpectrum spec = compute_contour_spectrum(v, co, progress);
  std::printf("contour spectrum of the SDF at %zu values: %.2f s\n", spec.values.size(), now() - t);

  if (do_512) {
    t = now();
    const ScalarVolume fine = refined(v);
    std::printf("(the 2x finer volume by trilinear interpolation: %.1f s)\n", now() - t);
    isosurface_round(fine, "refined", false);
  }
  return 0;
}
