#include "view3d.h"

#include <QFileInfo>
#include <QTimer>
#include <unordered_map>

#include <chrono>

#include <QColor>
#include <algorithm>
#include <cmath>
#include <QMouseEvent>
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkCellPicker.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkOutlineSource.h>
#include <vtkPlaneSource.h>
#include <vtkPNGWriter.h>
#include <vtkPoints.h>
#include <vtkWindowToImageFilter.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkColorTransferFunction.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>
#include <vtkSmartVolumeMapper.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>

namespace um::ui {

namespace {

// A mapper drawing polygons in per-polygon colours (surfaces, the GVD's facets, the aligned cells' faces).
vtkSmartPointer<vtkPolyDataMapper> cell_coloured_mapper(vtkPoints* points, vtkCellArray* polys,
                                                        vtkUnsignedCharArray* colors) {
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(polys);
  poly->GetCellData()->SetScalars(colors);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  mapper->SetScalarModeToUseCellData();
  return mapper;
}

}  // namespace

View3D::View3D(QWidget* parent) : QVTKOpenGLNativeWidget(parent) {
  auto window = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
  setRenderWindow(window);
  renderer_ = vtkSmartPointer<vtkRenderer>::New();
  renderer_->SetBackground(0.09, 0.09, 0.11);
  renderer_->SetBackground2(0.18, 0.18, 0.22);
  renderer_->GradientBackgroundOn();
  window->AddRenderer(renderer_);
  stack_actor_ = vtkSmartPointer<vtkActor>::New();
  current_actor_ = vtkSmartPointer<vtkActor>::New();
  plane_actor_ = vtkSmartPointer<vtkActor>::New();
  surface_actor_ = vtkSmartPointer<vtkActor>::New();
  ecs_actor_ = vtkSmartPointer<vtkActor>::New();
  ecs_outline_actor_ = vtkSmartPointer<vtkActor>::New();
  gvd_actor_ = vtkSmartPointer<vtkActor>::New();
  aligned_actor_ = vtkSmartPointer<vtkActor>::New();
  path_actor_ = vtkSmartPointer<vtkActor>::New();
  patch_actor_ = vtkSmartPointer<vtkActor>::New();
  iso_actor_ = vtkSmartPointer<vtkActor>::New();
  for (auto& a : {stack_actor_, current_actor_, plane_actor_, surface_actor_, ecs_actor_, ecs_outline_actor_, gvd_actor_,
                  aligned_actor_, path_actor_, patch_actor_, iso_actor_})
    renderer_->AddActor(a);
  volume_actor_ = vtkSmartPointer<vtkVolume>::New();
  volume_actor_->VisibilityOff();
  volume_actor_->SetPickable(false);
  renderer_->AddVolume(volume_actor_);
  surface_actor_->VisibilityOff();
  for (auto& a : {ecs_actor_, ecs_outline_actor_, gvd_actor_, aligned_actor_, path_actor_, patch_actor_, iso_actor_}) {
    a->VisibilityOff();
    a->SetPickable(false);
  }
  current_actor_->SetPickable(false);
  plane_actor_->SetPickable(false);
}

void View3D::set_series(std::shared_ptr<const Series> series) {
  series_ = std::move(series);
  series_bbox_ = series_ ? compute_stats(*series_).bbox : Box2{};
  current_ = series_ && !series_->sections.empty() ? 0 : -1;
  rebuild_stack();
  rebuild_current();
  reset_camera();
}

void View3D::set_current_section(int section) {
  current_ = section;
  rebuild_current();
  // Paging through sections must not wait for a 3-D frame (tens of ms in software rendering):
  // the view is drawn once the events are through, one frame for any number of changes.
  if (render_scheduled_) return;
  render_scheduled_ = true;
  QTimer::singleShot(0, this, [this] {
    render_scheduled_ = false;
    renderWindow()->Render();
  });
}

void View3D::set_hidden_objects(std::set<std::string> hidden) {
  hidden_ = std::move(hidden);
  rebuild_stack();
  rebuild_current();
  renderWindow()->Render();
}

void View3D::set_contour_offsets(std::map<std::string, Vec3> offsets) {
  if (offsets == contour_offsets_) return;
  contour_offsets_ = std::move(offsets);
  rebuild_stack();
  rebuild_current();
  renderWindow()->Render();
}

void View3D::set_point_picking(bool on) {
  point_picking_ = on;
  setCursor(on ? Qt::CrossCursor : Qt::ArrowCursor);
}

QPoint View3D::display_position(Vec3 p) {
  renderWindow()->Render();  // the camera of the frame shown
  renderer_->SetWorldPoint(p.x, p.y, p.z, 1.0);
  renderer_->WorldToDisplay();
  double d[3];
  renderer_->GetDisplayPoint(d);
  return QPoint(static_cast<int>(std::lround(d[0])), static_cast<int>(std::lround(d[1])));
}

void View3D::set_surfaces(const std::vector<Surface>& surfaces) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors->SetNumberOfComponents(3);
  colors->SetName("colors");
  surface_owner_.clear();
  surface_names_.clear();
  surface_first_cell_.clear();
  for (const Surface& surface : surfaces) {
    const auto& [name, color, mesh, cable, groups] = surface;
    const bool by_group = groups && groups->size() == mesh->num_triangles();
    if (!mesh || hidden_.count(name)) continue;
    const auto owner = static_cast<std::uint32_t>(surface_names_.size());
    surface_names_.push_back(name);
    surface_first_cell_.push_back(surface_owner_.size());
    const bool by_section = cable && cable->triangle_section.size() == mesh->num_triangles();
    const vtkIdType base = points->GetNumberOfPoints();
    for (const Vec3& p : mesh->positions()) points->InsertNextPoint(p.x, p.y, p.z);
    const unsigned char rgb[3] = {static_cast<unsigned char>(255 * std::clamp(color.r, 0.f, 1.f)),
                                  static_cast<unsigned char>(255 * std::clamp(color.g, 0.f, 1.f)),
                                  static_cast<unsigned char>(255 * std::clamp(color.b, 0.f, 1.f))};
    for (std::size_t k = 0; k < mesh->num_triangles(); ++k) {
      const auto& t = mesh->triangles()[k];
      const vtkIdType ids[3] = {base + t[0], base + t[1], base + t[2]};
      polys->InsertNextCell(3, ids);
      if (by_group) {
        // Golden-angle hues: neighbouring group numbers get far-apart colours.
        const QColor c = QColor::fromHsvF(std::fmod(0.618034 * (*groups)[k], 1.0), 0.55, 0.95);
        const unsigned char hue[3] = {static_cast<unsigned char>(c.red()), static_cast<unsigned char>(c.green()),
                                      static_cast<unsigned char>(c.blue())};
        colors->InsertNextTypedTuple(hue);
      } else if (by_section) {
        // Sections alternate between the colour and a darker shade of it.
        const double shade = cable->triangle_section[k] % 2 ? 0.6 : 1.0;
        const unsigned char banded[3] = {static_cast<unsigned char>(rgb[0] * shade), static_cast<unsigned char>(rgb[1] * shade),
                                         static_cast<unsigned char>(rgb[2] * shade)};
        colors->InsertNextTypedTuple(banded);
      } else {
        colors->InsertNextTypedTuple(rgb);
      }
      surface_owner_.push_back(owner);
    }
  }
  surface_actor_->SetMapper(cell_coloured_mapper(points, polys, colors));
  surface_actor_->SetVisibility(polys->GetNumberOfCells() > 0);
  // With surfaces shown, the contour stack fades to a hint.
  stack_actor_->GetProperty()->SetOpacity(polys->GetNumberOfCells() > 0 ? 0.15 : 0.55);
  renderWindow()->Render();
}

void View3D::set_extracellular_space(std::shared_ptr<const SurfaceMesh> ecs, std::vector<std::int32_t> region) {
  if (!ecs || region.size() != ecs->num_triangles()) {
    ecs_actor_->VisibilityOff();
    ecs_outline_actor_->VisibilityOff();
    renderWindow()->Render();
    return;
  }
  auto points = vtkSmartPointer<vtkPoints>::New();
  for (const Vec3& p : ecs->positions()) points->InsertNextPoint(p.x, p.y, p.z);
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  for (std::size_t k = 0; k < ecs->num_triangles(); ++k) {
    if (region[k] < 0 || region[k] >= 6) continue;  // a wall: the object's own surface is drawn
    const auto& t = ecs->triangles()[k];
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell(3, ids);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(polys);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  ecs_actor_->SetMapper(mapper);
  vtkProperty* property = ecs_actor_->GetProperty();
  property->SetColor(0.55, 0.75, 0.95);
  property->SetOpacity(0.3);
  ecs_actor_->SetVisibility(polys->GetNumberOfCells() > 0);
  // The box's twelve edges, so its extent reads at any opacity.
  auto outline = vtkSmartPointer<vtkOutlineSource>::New();
  outline->SetBounds(poly->GetBounds());
  auto outline_mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  outline_mapper->SetInputConnection(outline->GetOutputPort());
  ecs_outline_actor_->SetMapper(outline_mapper);
  ecs_outline_actor_->GetProperty()->SetColor(0.75, 0.88, 1.0);
  ecs_outline_actor_->GetProperty()->SetLineWidth(2);
  ecs_outline_actor_->SetVisibility(polys->GetNumberOfCells() > 0);
  renderWindow()->Render();
}

void View3D::set_gvd(std::shared_ptr<const std::vector<Vec3>> points, const std::vector<GvdTriangle>& triangles) {
  if (!points || triangles.empty()) {
    gvd_actor_->VisibilityOff();
    renderWindow()->Render();
    return;
  }
  auto pts = vtkSmartPointer<vtkPoints>::New();
  for (const Vec3& p : *points) pts->InsertNextPoint(p.x, p.y, p.z);
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors->SetNumberOfComponents(3);
  colors->SetName("cell");
  for (const GvdTriangle& t : triangles) {
    const vtkIdType ids[3] = {t.v[0], t.v[1], t.v[2]};
    polys->InsertNextCell(3, ids);
    const unsigned char rgb[3] = {static_cast<unsigned char>(255 * t.color.r), static_cast<unsigned char>(255 * t.color.g),
                                  static_cast<unsigned char>(255 * t.color.b)};
    colors->InsertNextTypedTuple(rgb);
  }
  gvd_actor_->SetMapper(cell_coloured_mapper(pts, polys, colors));
  gvd_actor_->GetProperty()->SetOpacity(0.35);
  gvd_actor_->VisibilityOn();
  renderWindow()->Render();
}

void View3D::set_aligned_cells(std::shared_ptr<const AlignedCells> cells, const std::vector<std::uint32_t>& shown,
                               const std::vector<Color>& colors, double shrink) {
  if (!cells || shown.empty()) {
    aligned_actor_->VisibilityOff();
    renderWindow()->Render();
    return;
  }
  auto pts = vtkSmartPointer<vtkPoints>::New();
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  auto rgb_array = vtkSmartPointer<vtkUnsignedCharArray>::New();
  rgb_array->SetNumberOfComponents(3);
  rgb_array->SetName("cell");
  std::vector<vtkIdType> ids;
  for (std::size_t k = 0; k < shown.size(); ++k) {
    const AlignedCell& c = cells->cells[shown[k]];
    if (c.vertices.empty()) continue;
    Vec3 centre{};
    for (const Vec3& v : c.vertices) centre = centre + v;
    centre = (1.0 / static_cast<double>(c.vertices.size())) * centre;
    const vtkIdType base = pts->GetNumberOfPoints();
    for (const Vec3& v : c.vertices) {
      const Vec3 q = centre + (1.0 - shrink) * (v - centre);
      pts->InsertNextPoint(q.x, q.y, q.z);
    }
    const Color col = k < colors.size() ? colors[k] : Color{0.8f, 0.8f, 0.8f};
    const unsigned char rgb[3] = {static_cast<unsigned char>(255 * col.r), static_cast<unsigned char>(255 * col.g),
                                  static_cast<unsigned char>(255 * col.b)};
    for (const auto& f : c.faces) {
      ids.assign(f.begin(), f.end());
      for (vtkIdType& id : ids) id += base;
      polys->InsertNextCell(static_cast<vtkIdType>(ids.size()), ids.data());
      rgb_array->InsertNextTypedTuple(rgb);
    }
  }
  aligned_actor_->SetMapper(cell_coloured_mapper(pts, polys, rgb_array));
  aligned_actor_->GetProperty()->SetOpacity(0.55);
  aligned_actor_->GetProperty()->EdgeVisibilityOn();
  aligned_actor_->GetProperty()->SetEdgeColor(0.15, 0.15, 0.15);
  aligned_actor_->VisibilityOn();
  renderWindow()->Render();
}

void View3D::set_volume(std::shared_ptr<const ScalarVolume> volume, const TransferFunction& tf, bool shown) {
  if (!volume || volume->num_samples() == 0) {
    volume_actor_->VisibilityOff();
    volume_actor_->SetMapper(nullptr);
    volume_image_ = nullptr;
    volume_ = nullptr;
    renderWindow()->Render();
    return;
  }
  if (volume != volume_) {
    volume_ = std::move(volume);
    volume_image_ = vtkSmartPointer<vtkImageData>::New();
    volume_image_->SetDimensions(volume_->dims[0], volume_->dims[1], volume_->dims[2]);
    volume_image_->SetOrigin(volume_->origin.x, volume_->origin.y, volume_->origin.z);
    volume_image_->SetSpacing(volume_->spacing.x, volume_->spacing.y, volume_->spacing.z);
    auto values = vtkSmartPointer<vtkFloatArray>::New();
    // Shared with the ScalarVolume this view holds (save = 1: VTK never frees it).
    values->SetArray(const_cast<float*>(volume_->values.data()), static_cast<vtkIdType>(volume_->num_samples()), 1);
    values->SetName("values");
    volume_image_->GetPointData()->SetScalars(values);
    auto mapper = vtkSmartPointer<vtkSmartVolumeMapper>::New();
    mapper->SetInputData(volume_image_);
    volume_actor_->SetMapper(mapper);
    auto property = vtkSmartPointer<vtkVolumeProperty>::New();
    property->SetInterpolationTypeToLinear();
    property->ShadeOff();
    property->SetScalarOpacityUnitDistance(std::min({volume_->spacing.x, volume_->spacing.y, volume_->spacing.z}) * 4);
    volume_actor_->SetProperty(property);
  }
  volume_actor_->SetVisibility(shown);
  set_transfer_function(tf);
}

void View3D::set_transfer_function(const TransferFunction& tf) {
  if (!volume_) return;
  auto colours = vtkSmartPointer<vtkColorTransferFunction>::New();
  for (int i = 0; i <= 32; ++i) {
    const double v = tf.lo + (tf.hi - tf.lo) * i / 32.0;
    const Color c = tf.color(v);
    colours->AddRGBPoint(v, c.r, c.g, c.b);
  }
  auto opacity = vtkSmartPointer<vtkPiecewiseFunction>::New();
  for (const auto& p : tf.opacity) opacity->AddPoint(p.value, p.opacity);
  volume_actor_->GetProperty()->SetColor(colours);
  volume_actor_->GetProperty()->SetScalarOpacity(opacity);
  renderWindow()->Render();
}

void View3D::set_isosurface(std::shared_ptr<const SurfaceMesh> mesh, Color color, const std::vector<std::uint8_t>& highlight) {
  if (!mesh || mesh->num_triangles() == 0) {
    iso_actor_->VisibilityOff();
    renderWindow()->Render();
    return;
  }
  auto pts = vtkSmartPointer<vtkPoints>::New();
  pts->SetNumberOfPoints(static_cast<vtkIdType>(mesh->num_vertices()));
  for (std::size_t i = 0; i < mesh->num_vertices(); ++i) {
    const Vec3& p = mesh->positions()[i];
    pts->SetPoint(static_cast<vtkIdType>(i), p.x, p.y, p.z);
  }
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  polys->AllocateExact(static_cast<vtkIdType>(mesh->num_triangles()), static_cast<vtkIdType>(3 * mesh->num_triangles()));
  for (const auto& t : mesh->triangles()) {
    const vtkIdType ids[3] = {t[0], t[1], t[2]};
    polys->InsertNextCell(3, ids);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(pts);
  poly->SetPolys(polys);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  if (highlight.size() == mesh->num_triangles()) {
    auto colours = vtkSmartPointer<vtkUnsignedCharArray>::New();
    colours->SetNumberOfComponents(3);
    colours->SetNumberOfTuples(static_cast<vtkIdType>(highlight.size()));
    const unsigned char base[3] = {static_cast<unsigned char>(255 * color.r), static_cast<unsigned char>(255 * color.g),
                                   static_cast<unsigned char>(255 * color.b)};
    const unsigned char lit[3] = {230, 20, 190};
    for (std::size_t t = 0; t < highlight.size(); ++t)
      colours->SetTypedTuple(static_cast<vtkIdType>(t), highlight[t] ? lit : base);
    poly->GetCellData()->SetScalars(colours);
    mapper->SetScalarModeToUseCellData();
    mapper->ScalarVisibilityOn();
  } else {
    mapper->ScalarVisibilityOff();
  }
  iso_actor_->SetMapper(mapper);
  iso_actor_->GetProperty()->SetColor(color.r, color.g, color.b);
  iso_actor_->GetProperty()->SetOpacity(1.0);
  iso_actor_->VisibilityOn();
  renderWindow()->Render();
}

void View3D::set_patch(std::shared_ptr<const SurfaceMesh> mesh, const std::vector<std::uint32_t>& triangles) {
  if (!mesh || triangles.empty()) {
    patch_actor_->VisibilityOff();
    renderWindow()->Render();
    return;
  }
  auto points = vtkSmartPointer<vtkPoints>::New();
  points->SetDataTypeToDouble();
  auto polys = vtkSmartPointer<vtkCellArray>::New();
  std::unordered_map<std::uint32_t, vtkIdType> id;
  for (std::uint32_t t : triangles) {
    vtkIdType c[3];
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t v = mesh->triangles()[t][k];
      auto [it, fresh] = id.emplace(v, 0);
      if (fresh) {
        const Vec3 p = mesh->positions()[v];
        it->second = points->InsertNextPoint(p.x, p.y, p.z);
      }
      c[k] = it->second;
    }
    polys->InsertNextCell(3, c);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(polys);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  // Drawn on the surface it covers: pulled towards the viewer so that it wins the depth test.
  mapper->SetResolveCoincidentTopologyToPolygonOffset();
  mapper->SetRelativeCoincidentTopologyPolygonOffsetParameters(-2, -2);
  patch_actor_->SetMapper(mapper);
  patch_actor_->GetProperty()->SetColor(1.0, 0.15, 0.85);
  patch_actor_->VisibilityOn();
  renderWindow()->Render();
}

void View3D::set_path(const std::vector<Vec3>& path) {
  if (path.size() < 2) {
    path_actor_->VisibilityOff();
    renderWindow()->Render();
    return;
  }
  auto points = vtkSmartPointer<vtkPoints>::New();
  for (const Vec3& p : path) points->InsertNextPoint(p.x, p.y, p.z);
  auto lines = vtkSmartPointer<vtkCellArray>::New();
  lines->InsertNextCell(static_cast<vtkIdType>(path.size()));
  for (vtkIdType i = 0; i < static_cast<vtkIdType>(path.size()); ++i) lines->InsertCellPoint(i);
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetLines(lines);
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(poly);
  path_actor_->SetMapper(mapper);
  path_actor_->GetProperty()->SetColor(1.0, 0.95, 0.2);
  path_actor_->GetProperty()->SetLineWidth(5);
  path_actor_->VisibilityOn();
  renderWindow()->Render();
}

std::vector<double> View3D::render_rotating(int frames) {
  std::vector<double> ms;
  vtkCamera* cam = renderer_->GetActiveCamera();
  renderWindow()->Render();  // the first frame uploads the geometry: not a rotation frame
  check_renderer();
  for (int k = 0; k < frames; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    cam->Azimuth(360.0 / std::max(1, frames));
    renderWindow()->Render();
    renderWindow()->WaitForCompletion();
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  return ms;
}

void View3D::reset_camera() {
  renderer_->ResetCamera();
  vtkCamera* cam = renderer_->GetActiveCamera();
  cam->Elevation(-60);
  cam->OrthogonalizeViewUp();
  renderer_->ResetCamera();
  renderWindow()->Render();
  check_renderer();
}

int View3D::multisamples() { return renderWindow()->GetMultiSamples(); }

bool View3D::save_png(const QString& path) {
  renderWindow()->Render();
  auto grab = vtkSmartPointer<vtkWindowToImageFilter>::New();
  grab->SetInput(renderWindow());
  grab->ReadFrontBufferOff();
  grab->Update();
  auto writer = vtkSmartPointer<vtkPNGWriter>::New();
  writer->SetFileName(path.toStdString().c_str());
  writer->SetInputConnection(grab->GetOutputPort());
  writer->Write();
  return writer->GetErrorCode() == 0 && QFileInfo(path).size() > 0;
}

void View3D::check_renderer() {
  if (!renderer_name_.empty()) return;
  // Once a frame has been drawn the OpenGL context exists and names its renderer.
  const std::string caps = renderWindow()->ReportCapabilities();
  const std::string key = "OpenGL renderer string:";
  const std::size_t at = caps.find(key);
  if (at == std::string::npos) return;
  const std::size_t end = caps.find('\n', at);
  renderer_name_ = caps.substr(at + key.size(), end == std::string::npos ? std::string::npos : end - at - key.size());
  renderer_name_.erase(0, renderer_name_.find_first_not_of(' '));
  // Software rasterisers shade every sample: multisampling cost 35 % of a frame on llvmpipe
  // (performance.md), so there edges stay unsmoothed.
  for (const char* software : {"llvmpipe", "softpipe", "SWR", "Software"})
    if (renderer_name_.find(software) != std::string::npos) {
      renderWindow()->SetMultiSamples(0);
      renderWindow()->Render();
      break;
    }
}

namespace {
vtkSmartPointer<vtkPolyData> contour_lines(const Series& s, const std::set<std::string>& hidden,
                                           const std::map<std::string, Vec3>& offsets, int only_section,
                                           std::vector<std::pair<int, std::string>>* owner) {
  auto points = vtkSmartPointer<vtkPoints>::New();
  auto lines = vtkSmartPointer<vtkCellArray>::New();
  auto colors = vtkSmartPointer<vtkUnsignedCharArray>::New();
  colors->SetNumberOfComponents(3);
  colors->SetName("colors");
  for (std::size_t si = 0; si < s.sections.size(); ++si) {
    if (only_section >= 0 && static_cast<int>(si) != only_section) continue;
    const Section& sec = s.sections[si];
    for (const Contour& c : sec.contours) {
      if (hidden.count(c.name) || c.points.size() < 2) continue;
      const vtkIdType first = points->GetNumberOfPoints();
      const auto moved = offsets.find(c.name);
      const Vec3 offset = moved == offsets.end() ? Vec3{0, 0, 0} : moved->second;
      for (const Vec2& p : c.points) points->InsertNextPoint(p.x + offset.x, p.y + offset.y, sec.z + offset.z);
      const vtkIdType n = static_cast<vtkIdType>(c.points.size());
      lines->InsertNextCell(c.closed ? n + 1 : n);
      for (vtkIdType i = 0; i < n; ++i) lines->InsertCellPoint(first + i);
      if (c.closed) lines->InsertCellPoint(first);
      const unsigned char rgb[3] = {static_cast<unsigned char>(255 * std::clamp(c.border.r, 0.f, 1.f)),
                                    static_cast<unsigned char>(255 * std::clamp(c.border.g, 0.f, 1.f)),
                                    static_cast<unsigned char>(255 * std::clamp(c.border.b, 0.f, 1.f))};
      colors->InsertNextTypedTuple(rgb);
      if (owner) owner->emplace_back(static_cast<int>(si), c.name);
    }
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetLines(lines);
  poly->GetCellData()->SetScalars(colors);
  return poly;
}
}  // namespace

void View3D::rebuild_stack() {
  cell_owner_.clear();
  if (!series_) return;
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(contour_lines(*series_, hidden_, contour_offsets_, -1, &cell_owner_));
  stack_actor_->SetMapper(mapper);
  stack_actor_->GetProperty()->SetOpacity(0.55);
  stack_actor_->GetProperty()->SetLineWidth(1.0);
}

void View3D::rebuild_current() {
  if (!series_ || current_ < 0 || current_ >= static_cast<int>(series_->sections.size())) return;
  auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
  mapper->SetInputData(contour_lines(*series_, hidden_, contour_offsets_, current_, nullptr));
  current_actor_->SetMapper(mapper);
  current_actor_->GetProperty()->SetLineWidth(3.0);
  const Box2& bbox = series_bbox_;
  if (bbox.empty()) return;
  const double z = series_->sections[static_cast<std::size_t>(current_)].z;
  auto plane = vtkSmartPointer<vtkPlaneSource>::New();
  plane->SetOrigin(bbox.lo.x, bbox.lo.y, z);
  plane->SetPoint1(bbox.hi.x, bbox.lo.y, z);
  plane->SetPoint2(bbox.lo.x, bbox.hi.y, z);
  auto pm = vtkSmartPointer<vtkPolyDataMapper>::New();
  pm->SetInputConnection(plane->GetOutputPort());
  plane_actor_->SetMapper(pm);
  plane_actor_->GetProperty()->SetColor(0.4, 0.6, 1.0);
  plane_actor_->GetProperty()->SetOpacity(0.15);
}

void View3D::mousePressEvent(QMouseEvent* e) {
  press_pos_ = e->pos();
  QVTKOpenGLNativeWidget::mousePressEvent(e);
}

void View3D::mouseReleaseEvent(QMouseEvent* e) {
  QVTKOpenGLNativeWidget::mouseReleaseEvent(e);
  if (e->button() != Qt::LeftButton || (e->pos() - press_pos_).manhattanLength() > 3) return;
  const double ratio = devicePixelRatioF();
  pick_at(static_cast<int>(e->pos().x() * ratio), static_cast<int>((height() - e->pos().y() - 1) * ratio));
}

void View3D::pick_at(int x, int y) {
  auto picker = vtkSmartPointer<vtkCellPicker>::New();
  picker->SetTolerance(0.005);
  if (!picker->Pick(x, y, 0, renderer_)) return;
  if (point_picking_) {
    double p[3];
    picker->GetPickPosition(p);
    emit point_picked(Vec3{p[0], p[1], p[2]});
    return;
  }
  if (picker->GetActor() == surface_actor_) {
    const vtkIdType cell = picker->GetCellId();
    if (cell >= 0 && static_cast<std::size_t>(cell) < surface_owner_.size()) {
      double p[3];
      picker->GetPickPosition(p);
      const std::uint32_t owner = surface_owner_[static_cast<std::size_t>(cell)];
      const long triangle = static_cast<long>(static_cast<std::size_t>(cell) - surface_first_cell_[owner]);
      emit surface_clicked(QString::fromStdString(surface_names_[owner]), p[2], triangle);
      emit surface_point_clicked(QString::fromStdString(surface_names_[owner]), triangle, Vec3{p[0], p[1], p[2]});
    }
    return;
  }
  if (picker->GetActor() == stack_actor_) {
    const vtkIdType cell = picker->GetCellId();
    if (cell >= 0 && static_cast<std::size_t>(cell) < cell_owner_.size())
      emit contour_clicked(cell_owner_[static_cast<std::size_t>(cell)].first,
                           QString::fromStdString(cell_owner_[static_cast<std::size_t>(cell)].second));
  }
}

}  // namespace um::ui
