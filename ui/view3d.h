#pragma once
// The 3-D view (VTK inside Qt): the traced contours stacked at their z in object colours, the
// current section's contours drawn bold on a translucent plane. Clicking a contour jumps to
// its section. Surface meshes join this view when reconstruction lands (issue 3).
#include <QPoint>
#include <QVTKOpenGLNativeWidget.h>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <vtkSmartPointer.h>

#include <tuple>

#include "model/series.h"
#include "model/surface_mesh.h"

class vtkRenderer;
class vtkActor;
class vtkPolyData;

namespace um::ui {

class View3D : public QVTKOpenGLNativeWidget {
  Q_OBJECT
 public:
  explicit View3D(QWidget* parent = nullptr);
  void set_series(std::shared_ptr<const Series> series);
  void set_current_section(int section);
  void set_hidden_objects(std::set<std::string> hidden);
  /// Shows reconstructed surfaces (object colour, name) in place of nothing; empty clears.
  void set_surfaces(const std::vector<std::tuple<std::string, Color, std::shared_ptr<const SurfaceMesh>>>& surfaces);
  void reset_camera();

 signals:
  /// A contour was clicked: its section position and object name.
  void contour_clicked(int section, QString name);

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
  vtkSmartPointer<vtkActor> stack_actor_, current_actor_, plane_actor_, surface_actor_;
  std::vector<std::pair<int, std::string>> cell_owner_;  // per line cell: section, object
  QPoint press_pos_;
};

}  // namespace um::ui
