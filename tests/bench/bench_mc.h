#pragma once
// The route PyReconstruct and TrakEM2 users take to a surface, for the benchmarks to compare
// against: rasterise an object's traces section by section (each trace filled on its own and
// OR-ed, as PyReconstruct does, so duplicates do not cancel), then run discrete marching cubes
// (VTK's vtkDiscreteFlyingEdges3D) on the stack. Header-only, for the benchmark programs.
#include <vtkCellArray.h>
#include <vtkDiscreteFlyingEdges3D.h>
#include <vtkImageData.h>
#include <vtkPolyData.h>
#include <vtkSmartPointer.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "model/series.h"
#include "model/surface_mesh.h"

namespace um::bench {

/// Scanline fill of the traces into one slice of nx × ny pixels of size px from (x0, y0).
inline void rasterise(const std::vector<const Contour*>& cs, double x0, double y0, double px, int nx, int ny,
                      unsigned char* slice) {
  std::vector<double> xs;
  for (const Contour* c : cs) {
    const auto& p = c->points;
    for (int j = 0; j < ny; ++j) {
      const double y = y0 + (j + 0.5) * px;
      xs.clear();
      for (std::size_t i = 0; i < p.size(); ++i) {
        const Vec2 a = p[i], b = p[(i + 1) % p.size()];
        if ((a.y <= y) != (b.y <= y)) xs.push_back(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
      }
      std::sort(xs.begin(), xs.end());
      for (std::size_t k = 0; k + 1 < xs.size(); k += 2) {
        const int i0 = std::max(0, static_cast<int>(std::ceil((xs[k] - x0) / px - 0.5)));
        const int i1 = std::min(nx - 1, static_cast<int>(std::floor((xs[k + 1] - x0) / px - 0.5)));
        for (int i = i0; i <= i1; ++i) slice[static_cast<std::size_t>(j) * nx + i] = 1;
      }
    }
  }
}

struct MarchingCubesSurface {
  SurfaceMesh mesh;
  std::size_t skipped_cells = 0;  ///< non-triangles and triangles naming a point twice
};

/// The object's surface by rasterise + marching cubes: pixel px, slices `dz` apart (the mean
/// section spacing), the grid the object's bounding box padded by 2 pixels and one slice.
inline MarchingCubesSurface marching_cubes_surface(const Series& s, const std::string& name, double px, double dz) {
  Box2 box;
  int s_first = -1, s_last = -1;
  for (std::size_t i = 0; i < s.sections.size(); ++i)
    for (const auto& c : s.sections[i].contours)
      if (c.closed && c.name == name) {
        box.extend(bounding_box(c.points));
        if (s_first < 0) s_first = static_cast<int>(i);
        s_last = static_cast<int>(i);
      }
  MarchingCubesSurface out;
  if (s_first < 0) return out;
  const double x0 = box.lo.x - 2 * px, y0 = box.lo.y - 2 * px;
  const int nx = static_cast<int>(std::ceil((box.hi.x - box.lo.x) / px)) + 4;
  const int ny = static_cast<int>(std::ceil((box.hi.y - box.lo.y) / px)) + 4;
  const int nz = s_last - s_first + 3;
  auto image = vtkSmartPointer<vtkImageData>::New();
  image->SetDimensions(nx, ny, nz);
  image->SetSpacing(px, px, dz);
  image->SetOrigin(x0 + 0.5 * px, y0 + 0.5 * px, s.sections[static_cast<std::size_t>(s_first)].z - dz);
  image->AllocateScalars(VTK_UNSIGNED_CHAR, 1);
  auto* voxels = static_cast<unsigned char*>(image->GetScalarPointer());
  std::fill(voxels, voxels + static_cast<std::size_t>(nx) * ny * nz, 0);
  for (int z = s_first; z <= s_last; ++z) {
    std::vector<const Contour*> cs;
    for (const auto& c : s.sections[static_cast<std::size_t>(z)].contours)
      if (c.closed && c.name == name) cs.push_back(&c);
    rasterise(cs, x0, y0, px, nx, ny, voxels + static_cast<std::size_t>(z - s_first + 1) * nx * ny);
  }
  auto mc = vtkSmartPointer<vtkDiscreteFlyingEdges3D>::New();
  mc->SetInputData(image);
  mc->SetValue(0, 1);
  mc->ComputeNormalsOff();
  mc->ComputeGradientsOff();
  mc->Update();
  vtkPolyData* poly = mc->GetOutput();
  for (vtkIdType i = 0; i < poly->GetNumberOfPoints(); ++i) {
    double p[3];
    poly->GetPoint(i, p);
    out.mesh.add_vertex({p[0], p[1], p[2]});
  }
  vtkCellArray* polys = poly->GetPolys();
  polys->InitTraversal();
  vtkIdType npts;
  const vtkIdType* ids;
  while (polys->GetNextCell(npts, ids)) {
    if (npts == 3 && ids[0] != ids[1] && ids[1] != ids[2] && ids[0] != ids[2])
      out.mesh.add_triangle(static_cast<std::uint32_t>(ids[0]), static_cast<std::uint32_t>(ids[1]),
                            static_cast<std::uint32_t>(ids[2]));
    else
      ++out.skipped_cells;
  }
  return out;
}

/// Mean spacing of the section planes.
inline double mean_section_spacing(const Series& s) {
  double dz = 0;
  for (std::size_t i = 1; i < s.sections.size(); ++i) dz += s.sections[i].z - s.sections[i - 1].z;
  return dz / static_cast<double>(std::max<std::size_t>(1, s.sections.size() - 1));
}

}  // namespace um::bench
