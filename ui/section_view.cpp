#include "section_view.h"

#include <QGraphicsPathItem>
#include <QGraphicsScene>
#include <QMouseEvent>
#include <QWheelEvent>
#include <array>
#include <cmath>
#include <map>
#include <vector>

namespace um::ui {

namespace {
QColor to_qcolor(const Color& c, int alpha = 255) {
  return QColor::fromRgbF(std::clamp(c.r, 0.f, 1.f), std::clamp(c.g, 0.f, 1.f), std::clamp(c.b, 0.f, 1.f),
                          alpha / 255.0);
}
constexpr int kNameRole = 0;
// A one-pixel cosmetic pen takes Qt's fast path; 1.2 px went through the stroker and cost 20 %
// of the densest excel section's paint (performance.md).
constexpr double kTracePen = 1.0;
}  // namespace

SectionView::SectionView(QWidget* parent) : QGraphicsView(parent), scene_(new QGraphicsScene(this)) {
  setScene(scene_);
  setRenderHint(QPainter::Antialiasing);
  // The scene is rebuilt on every section change: an index would be built for nothing.
  scene_->setItemIndexMethod(QGraphicsScene::NoIndex);
  setDragMode(QGraphicsView::ScrollHandDrag);
  setTransformationAnchor(QGraphicsView::AnchorUnderMouse);
  setBackgroundBrush(QColor(24, 24, 28));
  setViewportUpdateMode(QGraphicsView::FullViewportUpdate);
  scale(1, -1);  // section coordinates are y up
}

void SectionView::set_series(std::shared_ptr<const Series> series) {
  series_ = std::move(series);
  current_ = series_ && !series_->sections.empty() ? 0 : -1;
  fitted_ = false;
  rebuild();
}

void SectionView::show_section(int section) {
  if (!series_ || section < 0 || section >= static_cast<int>(series_->sections.size())) return;
  current_ = section;
  rebuild();
}

void SectionView::set_hidden_objects(std::set<std::string> hidden) {
  hidden_ = std::move(hidden);
  rebuild();
}

void SectionView::set_selected_object(const std::string& name) {
  selected_ = name;
  rebuild();
}

void SectionView::fit_all() {
  if (!series_) return;
  const SeriesStats st = compute_stats(*series_);
  if (st.bbox.empty()) return;
  const double m = 0.05 * std::max(st.bbox.hi.x - st.bbox.lo.x, st.bbox.hi.y - st.bbox.lo.y);
  QRectF r(QPointF(st.bbox.lo.x - m, st.bbox.lo.y - m), QPointF(st.bbox.hi.x + m, st.bbox.hi.y + m));
  scene_->setSceneRect(r.adjusted(-r.width(), -r.height(), r.width(), r.height()));
  fitInView(r, Qt::KeepAspectRatio);
}

void SectionView::set_bisectors(int section, std::vector<Bisector> bisectors) {
  bisector_section_ = bisectors.empty() ? -1 : section;
  bisectors_ = std::move(bisectors);
  rebuild();
}

void SectionView::rebuild() {
  scene_->clear();
  if (!series_ || current_ < 0) return;
  const Section& sec = series_->sections[static_cast<std::size_t>(current_)];
  // One even-odd path per object, so that nested contours (holes) show as holes.
  std::map<std::string, std::pair<QPainterPath, const Contour*>> regions;
  std::vector<std::string> order;
  for (const Contour& c : sec.contours) {
    if (hidden_.count(c.name) || c.points.size() < 2) continue;
    QPainterPath path;
    path.moveTo(c.points[0].x, c.points[0].y);
    for (std::size_t i = 1; i < c.points.size(); ++i) path.lineTo(c.points[i].x, c.points[i].y);
    const bool selected = !selected_.empty() && c.name == selected_;
    if (c.closed) {
      path.closeSubpath();
      auto [it, inserted] = regions.try_emplace(c.name, QPainterPath(), &c);
      if (inserted) order.push_back(c.name);
      it->second.first.addPath(path);
      continue;
    }
    auto* item = scene_->addPath(path);
    QPen pen(selected ? QColor(Qt::white) : to_qcolor(c.border), selected ? 2.5 : kTracePen);
    pen.setCosmetic(true);
    item->setPen(pen);
    item->setData(kNameRole, QString::fromStdString(c.name));
    item->setToolTip(QString::fromStdString(c.name) + " (open trace)");
  }
  for (const std::string& name : order) {
    auto& [path, first] = regions[name];
    path.setFillRule(Qt::OddEvenFill);
    auto* item = scene_->addPath(path);
    const bool selected = !selected_.empty() && name == selected_;
    QPen pen(selected ? QColor(Qt::white) : to_qcolor(first->border), selected ? 2.5 : kTracePen);
    pen.setCosmetic(true);
    item->setPen(pen);
    item->setBrush(to_qcolor(first->fill, selected ? 110 : 60));
    item->setData(kNameRole, QString::fromStdString(name));
    item->setToolTip(QString::fromStdString(name));
  }
  if (current_ == bisector_section_) {
    // One path per colour: a diagram has thousands of segments.
    std::map<std::array<int, 3>, QPainterPath> by_colour;
    for (const Bisector& s : bisectors_) {
      const QColor q = to_qcolor(s.color);
      QPainterPath& path = by_colour[{q.red(), q.green(), q.blue()}];
      path.moveTo(s.a.x, s.a.y);
      path.lineTo(s.b.x, s.b.y);
    }
    for (const auto& [rgb, path] : by_colour) {
      auto* item = scene_->addPath(path);
      QPen pen(QColor(rgb[0], rgb[1], rgb[2]).lighter(140), 1.6);
      pen.setCosmetic(true);
      item->setPen(pen);
      item->setZValue(1);  // over the contours; carries no name, so clicks pass to them
    }
  }
  if (!fitted_) {
    fit_all();
    fitted_ = true;
  }
  viewport()->update();
}

void SectionView::wheelEvent(QWheelEvent* e) {
  const double factor = std::pow(1.0015, e->angleDelta().y());
  scale(factor, factor);
  viewport()->update();
}

void SectionView::mousePressEvent(QMouseEvent* e) {
  if (e->button() == Qt::LeftButton) {
    const QPointF p = mapToScene(e->pos());
    // Innermost (smallest) closed contour under the cursor wins.
    QString best;
    double best_area = 0;
    for (QGraphicsItem* it : scene_->items(p)) {
      auto* path = dynamic_cast<QGraphicsPathItem*>(it);
      if (!path || path->data(kNameRole).toString().isEmpty() || !path->path().contains(p)) continue;
      const QRectF b = path->path().boundingRect();
      const double area = b.width() * b.height();
      if (best.isEmpty() || area < best_area) {
        best = path->data(kNameRole).toString();
        best_area = area;
      }
    }
    if (!best.isEmpty()) emit object_clicked(best);
  }
  QGraphicsView::mousePressEvent(e);
}

void SectionView::drawForeground(QPainter* painter, const QRectF&) {
  if (!series_) return;
  // A scale bar of a round length in series units, about a fifth of the view wide.
  painter->save();
  painter->resetTransform();
  const double units_per_px = 1.0 / std::abs(transform().m11());
  const double target = units_per_px * viewport()->width() / 5.0;
  const double p10 = std::pow(10.0, std::floor(std::log10(target)));
  double len = p10;
  for (double m : {2.0, 5.0, 10.0})
    if (p10 * m <= target) len = p10 * m;
  const int px = static_cast<int>(len / units_per_px);
  const int x0 = 16, y0 = viewport()->height() - 20;
  painter->setPen(QPen(Qt::white, 3));
  painter->drawLine(x0, y0, x0 + px, y0);
  painter->setPen(Qt::white);
  painter->drawText(x0, y0 - 8, QString("%1 %2").arg(len).arg(QString::fromStdString(series_->units)));
  if (current_ >= 0) {
    const Section& s = series_->sections[static_cast<std::size_t>(current_)];
    painter->drawText(x0, 20, QString("section %1   z = %2 %3").arg(s.index).arg(s.z).arg(QString::fromStdString(series_->units)));
  }
  painter->restore();
}

}  // namespace um::ui
