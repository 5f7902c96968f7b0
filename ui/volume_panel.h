#pragma once
// The Volume panel: what volume is open, the isovalue (a slider over the value range), whether
// the isosurface and the volume rendering are shown, and the transfer-function editor: an
// opacity ramp of draggable points and a colour map over the value range, drawn over the contour
// spectrum's curves (area, volume below and gradient integral against the value, each scaled to
// the plot's height) with the isovalue marked.
#include <QWidget>

#include <memory>
#include <vector>

#include "algo/contour_spectrum.h"
#include "contour_tree_view.h"
#include "core/geometry.h"

class QCheckBox;
class QComboBox;
class QDoubleSpinBox;
class QLabel;
class QSlider;

namespace um::ui {

/// A piecewise-linear opacity over the value range and a colour map, as the 3-D view uses them.
struct TransferFunction {
  struct Point {
    double value = 0;    ///< field value
    double opacity = 0;  ///< 0..1
  };
  std::vector<Point> opacity;  ///< sorted by value
  int colormap = 0;            ///< 0: diverging blue-white-red about 0, 1: greys, 2: rainbow
  double lo = 0, hi = 1;       ///< the colour map's range
  /// The colour of a value (components 0..1).
  Color color(double value) const;
};

class TransferFunctionEditor : public QWidget {
  Q_OBJECT
 public:
  explicit TransferFunctionEditor(QWidget* parent = nullptr);
  /// A new value range and spectrum (null: none); resets the ramp to a default for the field.
  void set_range(double lo, double hi, std::shared_ptr<const ContourSpectrum> spectrum, bool signed_distance);
  void set_isovalue(double v);
  const TransferFunction& function() const { return tf_; }
  void set_colormap(int map);
  QSize sizeHint() const override { return {320, 160}; }

 signals:
  void changed();
  /// A click with the Shift key (or a double click) on the plot: move the isovalue there.
  void isovalue_picked(double v);

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent* e) override;
  void mouseMoveEvent(QMouseEvent* e) override;
  void mouseReleaseEvent(QMouseEvent* e) override;
  void mouseDoubleClickEvent(QMouseEvent* e) override;

 private:
  QRectF plot() const;
  double value_at(double x) const;
  double x_of(double v) const;
  TransferFunction tf_;
  std::shared_ptr<const ContourSpectrum> spectrum_;
  double range_lo_ = 0, range_hi_ = 1;  ///< the plot's value axis (the field's range)
  double isovalue_ = 0;
  int dragging_ = -1;         ///< an opacity point
  int dragging_colour_ = -1;  ///< 0, 1: the colour map's low or high end
};

class VolumePanel : public QWidget {
  Q_OBJECT
 public:
  explicit VolumePanel(QWidget* parent = nullptr);
  /// A volume was opened or computed: its description, value range and spectrum.
  void set_volume(const QString& summary, double lo, double hi, std::shared_ptr<const ContourSpectrum> spectrum,
                  bool signed_distance);
  void clear();
  double isovalue() const;
  void set_isovalue(double v);
  bool isosurface_shown() const;
  void set_isosurface_shown(bool on);
  bool rendering_shown() const;
  void set_rendering_shown(bool on);
  void set_isosurface_summary(const QString& text);
  const TransferFunction& transfer_function() const { return editor_->function(); }
  ContourTreeView* tree_view() const { return tree_view_; }
  /// The simplification threshold, as a fraction of the value range.
  double persistence_fraction() const;

 signals:
  void persistence_changed(double fraction);
  void isovalue_changed(double v);
  void isosurface_toggled(bool on);
  void rendering_toggled(bool on);
  void transfer_function_changed();

 private:
  double lo_ = 0, hi_ = 1;
  QLabel* summary_;
  QLabel* iso_summary_;
  QSlider* slider_;
  QDoubleSpinBox* value_;
  QCheckBox* show_iso_;
  QCheckBox* show_volume_;
  QComboBox* colormap_;
  TransferFunctionEditor* editor_;
  ContourTreeView* tree_view_;
  QDoubleSpinBox* persistence_;
};

}  // namespace um::ui
