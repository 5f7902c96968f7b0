#pragma once
// The 3-D view (VTK inside Qt): the traced contours stacked at their z in object colours, the
// current section's contours drawn bold on a translucent plane. Clicking a contour jumps to
// its section; clicking a surface selects its object and jumps to the nearest section.
#include <QPoint>
#include <QVTKOpenGLNativeWidget.h>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <vtkSmartPointer.h>

#include <array>
#include <tuple>

#include "algo/aligned_cells.h"
#include "model/cable_model.h"
#include "model/series.h"
#include "model/surface_mesh.h"
#include "model/volume.h"
#include "volume_panel.h"

class vtkRenderer;
class vtkActor;
class vtkPolyData;
class vtkVolume;
class vtkImageData;

namespace um::ui {

class View3D : public QVTKOpenGLNativeWidget {
  Q_OBJECT
 public:
  explicit View3D(QWidget* parent = nullptr);
  void set_series(std::shared_ptr<const Series> series);
  void set_current_section(int section);
  void set_hidden_objects(std::set<std::string> hidden);
  /// Moves each named object's traced contours by its offset (series units), as an exploded
  /// view moves its surface; objects not named stay. Empty puts every contour back.
  void set_contour_offsets(std::map<std::string, Vec3> offsets);
  /// While on, a click in the view picks a point (on a surface, the diagram or a contour) and
  /// emits point_picked only: no selection, no jump to a section.
  void set_point_picking(bool on);
  /// Picks at a display position (VTK's pixels, origin bottom left) as a click there does.
  void pick_at(int x, int y);
  /// Where a world point appears in the view (VTK's display pixels, origin bottom left).
  QPoint display_position(Vec3 p);
  /// Shows reconstructed surfaces (object colour, name) in place of nothing; empty clears.
  /// One surface: its object's name and colour, the mesh, and optionally a cable section per
  /// triangle (neighbouring sections are drawn in alternating shades of the colour).
  struct Surface {
    std::string name;
    Color color;
    std::shared_ptr<const SurfaceMesh> mesh;
    std::shared_ptr<const CableModel> cable;
    /// A group per triangle (κCVT regions): each group its own hue.
    std::shared_ptr<const std::vector<std::uint32_t>> groups;
  };
  void set_surfaces(const std::vector<Surface>& surfaces);
  /// The extracellular space: its triangles on the box faces (regions 0..5 of algo/ecs.h) drawn
  /// translucent over the objects, with their edges, so the box and the cut are visible; the
  /// walls coincide with the object surfaces and are not drawn again. Null hides it.
  void set_extracellular_space(std::shared_ptr<const SurfaceMesh> ecs, std::vector<std::int32_t> region);
  /// A generalized Voronoi diagram over the surfaces: triangles (3 point indices each) in the
  /// colour of one of the two cells they separate, translucent, so the surfaces show through.
  /// Empty hides it.
  struct GvdTriangle {
    std::array<std::uint32_t, 3> v;
    Color color;
  };
  void set_gvd(std::shared_ptr<const std::vector<Vec3>> points, const std::vector<GvdTriangle>& triangles);
  /// Aligned cells: the cells `shown` (indices into cells->cells) with their faces shrunk by
  /// `shrink` (0-1) towards each cell's centre, in `colors` (one per shown cell), so that
  /// neighbouring cells stay apart. Null or none shown hides them.
  void set_aligned_cells(std::shared_ptr<const AlignedCells> cells, const std::vector<std::uint32_t>& shown,
                         const std::vector<Color>& colors, double shrink);
  /// A region of a surface drawn over it in a bright colour (a geodesic patch): the triangles
  /// `triangles` of `mesh`; none hides it.
  void set_patch(std::shared_ptr<const SurfaceMesh> mesh, const std::vector<std::uint32_t>& triangles);
  /// A path (a polyline, drawn thick and bright over everything); empty hides it.
  void set_path(const std::vector<Vec3>& path);
  /// A scalar volume drawn by volume rendering (VTK's smart mapper: the GPU ray caster where
  /// OpenGL allows, else the CPU one) with the transfer function's colours and opacities, over
  /// and through the surfaces. The view shares the volume's values (no copy) and keeps `volume`
  /// alive. Null hides it; `shown` false keeps it loaded but hidden.
  void set_volume(std::shared_ptr<const ScalarVolume> volume, const TransferFunction& tf, bool shown);
  /// New colours and opacities for the volume shown.
  void set_transfer_function(const TransferFunction& tf);
  /// An isosurface of the volume, opaque in `color`, the triangles flagged in `highlight` (one
  /// byte per triangle, or empty) in a bright magenta; null hides it.
  void set_isosurface(std::shared_ptr<const SurfaceMesh> mesh, Color color, const std::vector<std::uint8_t>& highlight = {});
  void reset_camera();
  /// Renders `frames` frames, turning the camera 360/frames degrees about the view's up axis
  /// before each, synchronously; the milliseconds each frame took, in order (for the UI
  /// benchmark: what rotating by mouse costs).
  std::vector<double> render_rotating(int frames);
  /// The OpenGL renderer drawing the view (empty before the first frame), and its multisampling.
  const std::string& renderer_name() const { return renderer_name_; }
  int multisamples();
  /// Renders a frame and writes the view's pixels (only the 3-D view) as PNG; false on failure.
  bool save_png(const QString& path);
  /// Triangles of the surfaces shown.
  std::size_t surface_triangles() const { return surface_owner_.size(); }

 signals:
  /// A contour was clicked: its section position and object name.
  void contour_clicked(int section, QString name);
  /// A surface was clicked: its object's name and the z of the picked point.
  void surface_clicked(QString name, double z, long triangle);
  /// A surface was clicked at `position` (series units) on its object's triangle `triangle`.
  void surface_point_clicked(QString name, long triangle, Vec3 position);
  /// In point picking (set_point_picking): the picked point, on whatever was hit.
  void point_picked(Vec3 position);

 protected:
  void mousePressEvent(QMouseEvent* e) override;
  void mouseReleaseEvent(QMouseEvent* e) override;

 private:
  void rebuild_stack();
  void rebuild_current();
  std::shared_ptr<const Series> series_;
  std::set<std::string> hidden_;
  int current_ = -1;
  vtkSmartPointer<vtkRenderer> renderer_;
  vtkSmartPointer<vtkActor> stack_actor_, current_actor_, plane_actor_, surface_actor_, ecs_actor_, ecs_outline_actor_, gvd_actor_, aligned_actor_, path_actor_, patch_actor_,
      iso_actor_;
  vtkSmartPointer<vtkVolume> volume_actor_;
  vtkSmartPointer<vtkImageData> volume_image_;
  std::shared_ptr<const ScalarVolume> volume_;
  std::vector<std::pair<int, std::string>> cell_owner_;  // per line cell: section, object
  std::vector<std::uint32_t> surface_owner_;  // per surface triangle: index into surface_names_
  std::vector<std::size_t> surface_first_cell_;  // per surface: its first triangle's cell
  std::vector<std::string> surface_names_;
  QPoint press_pos_;
  std::map<std::string, Vec3> contour_offsets_;
  bool point_picking_ = false;
  std::string renderer_name_;
  bool render_scheduled_ = false;
  Box2 series_bbox_;  ///< of the series' contours, for the current section's plane
  /// Learns the renderer after the first frame; turns multisampling off for a software one.
  void check_renderer();
};

}  // namespace um::ui
