#pragma once
// The contour tree drawn: nodes at the height of their value (highest at the top), leaves spread
// across in depth-first order from the lowest node, arcs as lines, the isovalue as a dashed line.
// A click near an arc selects it (the isosurface's components on that arc are then highlighted).
#include <QWidget>

#include <cstdint>
#include <memory>
#include <vector>

#include "algo/contour_tree.h"

namespace um::ui {

class ContourTreeView : public QWidget {
  Q_OBJECT
 public:
  explicit ContourTreeView(QWidget* parent = nullptr);
  void set_tree(std::shared_ptr<const SimplifiedContourTree> tree, double lo, double hi);
  void set_isovalue(double v);
  void set_selected(std::uint32_t arc);
  QSize sizeHint() const override { return {320, 180}; }

 signals:
  void arc_clicked(std::uint32_t arc);

 protected:
  void paintEvent(QPaintEvent*) override;
  void mousePressEvent(QMouseEvent* e) override;

 private:
  QPointF node_point(std::uint32_t n) const;
  std::shared_ptr<const SimplifiedContourTree> tree_;
  std::vector<double> x_;  ///< per node, 0..1
  double lo_ = 0, hi_ = 1, isovalue_ = 0;
  std::uint32_t selected_ = kNoArc;
};

}  // namespace um::ui
