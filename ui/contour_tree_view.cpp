#include "contour_tree_view.h"

#include <QMouseEvent>
#include <QPainter>

#include <algorithm>
#include <cmath>

namespace um::ui {

ContourTreeView::ContourTreeView(QWidget* parent) : QWidget(parent) {
  setMinimumHeight(120);
  setToolTip(tr("The contour tree: how the isosurface's components are born, merge, split and die as the value "
                "rises (up). Click a branch to highlight its components."));
}

void ContourTreeView::set_tree(std::shared_ptr<const SimplifiedContourTree> tree, double lo, double hi) {
  tree_ = std::move(tree);
  lo_ = lo;
  hi_ = hi > lo ? hi : lo + 1;
  selected_ = kNoArc;
  x_.clear();
  if (tree_ && !tree_->nodes.empty()) {
    // Depth-first from the lowest node: leaves get consecutive places, the others the mean of
    // the nodes they lead to.
    const std::size_t n = tree_->nodes.size();
    std::vector<std::vector<std::uint32_t>> next(n);
    for (const auto& a : tree_->arcs) {
      next[a.upper].push_back(a.lower);
      next[a.lower].push_back(a.upper);
    }
    x_.assign(n, -1);
    std::vector<std::uint32_t> order, parent(n, UINT32_MAX);
    std::vector<std::uint32_t> stack{0};
    std::vector<std::uint8_t> seen(n, 0);
    seen[0] = 1;
    while (!stack.empty()) {
      const std::uint32_t v = stack.back();
      stack.pop_back();
      order.push_back(v);
      for (std::uint32_t w : next[v])
        if (!seen[w]) seen[w] = 1, parent[w] = v, stack.push_back(w);
    }
    std::size_t leaves = 0;
    for (std::uint32_t v : order)
      if (v != 0 && next[v].size() == 1) ++leaves;
    double place = 0;
    std::vector<double> sum(n, 0);
    std::vector<int> count(n, 0);
    for (std::uint32_t v : order)
      if (v != 0 && next[v].size() == 1) x_[v] = leaves > 1 ? place++ / (leaves - 1) : 0.5;
    for (auto it = order.rbegin(); it != order.rend(); ++it) {
      const std::uint32_t v = *it;
      if (x_[v] < 0) x_[v] = count[v] ? sum[v] / count[v] : 0.5;
      if (parent[v] != UINT32_MAX) sum[parent[v]] += x_[v], ++count[parent[v]];
    }
  }
  update();
}

void ContourTreeView::set_isovalue(double v) {
  isovalue_ = v;
  update();
}

void ContourTreeView::set_selected(std::uint32_t arc) {
  selected_ = arc;
  update();
}

QPointF ContourTreeView::node_point(std::uint32_t n) const {
  const QRectF r(10, 8, width() - 20, height() - 16);
  const double t = (tree_->nodes[n].value - lo_) / (hi_ - lo_);
  return {r.left() + x_[n] * r.width(), r.bottom() - t * r.height()};
}

void ContourTreeView::paintEvent(QPaintEvent*) {
  QPainter g(this);
  g.setRenderHint(QPainter::Antialiasing);
  g.fillRect(rect(), QColor(250, 250, 250));
  if (!tree_ || tree_->nodes.empty()) {
    g.setPen(Qt::gray);
    g.drawText(rect(), Qt::AlignCenter, tr("No contour tree"));
    return;
  }
  for (std::uint32_t a = 0; a < tree_->arcs.size(); ++a) {
    const auto& arc = tree_->arcs[a];
    const bool crossing = tree_->nodes[arc.lower].value < isovalue_ && tree_->nodes[arc.upper].value >= isovalue_;
    QPen pen(crossing ? QColor(60, 60, 60) : QColor(170, 170, 170), crossing ? 1.6 : 1.0);
    if (a == selected_) pen = QPen(QColor(200, 0, 160), 3.0);
    g.setPen(pen);
    g.drawLine(node_point(arc.upper), node_point(arc.lower));
  }
  for (std::uint32_t n = 0; n < tree_->nodes.size(); ++n) {
    QColor c(90, 90, 90);
    switch (tree_->nodes[n].kind) {
      case CriticalKind::minimum: c = QColor(40, 90, 220); break;
      case CriticalKind::maximum: c = QColor(220, 60, 40); break;
      default: break;
    }
    g.setPen(Qt::NoPen);
    g.setBrush(c);
    g.drawEllipse(node_point(n), 2.5, 2.5);
  }
  const QRectF r(10, 8, width() - 20, height() - 16);
  const double y = r.bottom() - (isovalue_ - lo_) / (hi_ - lo_) * r.height();
  g.setPen(QPen(QColor(200, 0, 160), 1.2, Qt::DashLine));
  g.drawLine(QPointF(r.left(), y), QPointF(r.right(), y));
}

void ContourTreeView::mousePressEvent(QMouseEvent* e) {
  if (!tree_) return;
  const QPointF p = e->pos();
  double best = 8.0;
  std::uint32_t pick = kNoArc;
  for (std::uint32_t a = 0; a < tree_->arcs.size(); ++a) {
    const QPointF u = node_point(tree_->arcs[a].upper), l = node_point(tree_->arcs[a].lower);
    const QPointF d = l - u;
    const double len2 = d.x() * d.x() + d.y() * d.y();
    const double t = len2 > 0 ? std::clamp(((p - u).x() * d.x() + (p - u).y() * d.y()) / len2, 0.0, 1.0) : 0.0;
    const QPointF q = u + t * d;
    const double dist = std::hypot(p.x() - q.x(), p.y() - q.y());
    if (dist < best) best = dist, pick = a;
  }
  if (pick != kNoArc) emit arc_clicked(pick);
}

}  // namespace um::ui
