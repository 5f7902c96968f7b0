#include "section_view.h"

#include "algo/predicates.h"

#include <QDir>
#include <QFileInfo>
#include <QGraphicsPathItem>
#include <QGraphicsPixmapItem>
#include <QImageReader>
#include <QPixmap>
#include <QGraphicsScene>
#include <QMouseEvent>
#include <QWheelEvent>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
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
  selected_contour_ = -1;
  image_cache_.clear();
  image_failed_.clear();
  image_folder_.clear();
  if (series_ && !series_->source_path.empty()) {
    const QFileInfo source(QString::fromStdString(series_->source_path));
    image_folder_ = source.isDir() ? source.absoluteFilePath() : source.absolutePath();
  }
  current_ = series_ && !series_->sections.empty() ? 0 : -1;
  fitted_ = false;
  rebuild();
}

void SectionView::show_section(int section) {
  if (!series_ || section < 0 || section >= static_cast<int>(series_->sections.size())) return;
  if (section != current_) selected_contour_ = -1;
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
  if (st.bbox.empty()) {
    // No traces (images only, say): fit what is drawn.
    const QRectF drawn = scene_->itemsBoundingRect();
    if (!drawn.isEmpty()) fitInView(drawn, Qt::KeepAspectRatio);
    return;
  }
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

void SectionView::set_images_shown(bool shown) {
  images_shown_ = shown;
  rebuild();
}

QImage SectionView::image_at(const QString& path) {
  const auto it = image_cache_.find(path);
  if (it != image_cache_.end()) {
    it->second.used = ++image_clock_;
    return it->second.image;
  }
  if (image_failed_.count(path)) return {};
  QImageReader reader(path);
  reader.setAutoTransform(false);  // the series' transform places the pixels, not EXIF
  QImage image = reader.read();
  if (image.isNull()) {
    image_failed_.insert(path);
    emit image_problem(path, QFileInfo::exists(path) ? reader.errorString() : tr("no such file"));
    return {};
  }
  // A few sections' images stay in memory (paging back and forth); the oldest go first.
  constexpr std::size_t kKept = 12;
  while (image_cache_.size() >= kKept) {
    auto oldest = image_cache_.begin();
    for (auto i = image_cache_.begin(); i != image_cache_.end(); ++i)
      if (i->second.used < oldest->second.used) oldest = i;
    image_cache_.erase(oldest);
  }
  image_cache_[path] = {image, ++image_clock_};
  return image;
}

void SectionView::add_section_images(const Section& sec) {
  for (const SectionImage& im : sec.images) {
    const QString src = QString::fromStdString(im.src);
    const QString path = QFileInfo(src).isAbsolute() ? src : QDir(image_folder_).filePath(src);
    const QImage image = image_at(path);
    if (image.isNull()) continue;
    QGraphicsPixmapItem* pixmap = nullptr;
    const ImageFrame frame = image_frame(im, image.width(), image.height());
    if (frame.affine) {
      // (column, row) -> section: the affine map the three outer corners define.
      const double w = image.width(), h = image.height();
      const Vec2 ex = (1.0 / w) * (frame.top_right - frame.top_left);
      const Vec2 ey = (1.0 / h) * (frame.bottom_left - frame.top_left);
      pixmap = new QGraphicsPixmapItem(QPixmap::fromImage(image));
      pixmap->setTransform(QTransform(ex.x, ex.y, ey.x, ey.y, frame.top_left.x, frame.top_left.y));
    } else {
      // A polynomial placement: the image resampled on a grid in section coordinates at its
      // own pixel size, each sample taken from the pixel the stored transform maps it to.
      double x0 = frame.top_left.x, x1 = x0, y0 = frame.top_left.y, y1 = y0;
      const int steps = 32;
      for (int k = 0; k <= steps; ++k)
        for (const Vec2 p : {im.pixel_to_section({image.width() * k / double(steps), 0}),
                             im.pixel_to_section({image.width() * k / double(steps), double(image.height())}),
                             im.pixel_to_section({0, image.height() * k / double(steps)}),
                             im.pixel_to_section({double(image.width()), image.height() * k / double(steps)})})
          x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
      const double step = im.mag;
      const int nx = std::min(8192, static_cast<int>(std::ceil((x1 - x0) / step)));
      const int ny = std::min(8192, static_cast<int>(std::ceil((y1 - y0) / step)));
      if (nx <= 0 || ny <= 0) continue;
      const QImage source = image.convertToFormat(QImage::Format_ARGB32);
      QImage warped(nx, ny, QImage::Format_ARGB32);
      warped.fill(Qt::transparent);
      for (int j = 0; j < ny; ++j) {
        auto* row = reinterpret_cast<QRgb*>(warped.scanLine(j));
        const double y = y1 - (j + 0.5) * (y1 - y0) / ny;  // row 0 at the top (largest y)
        for (int i = 0; i < nx; ++i) {
          const Vec2 stored = im.transform.forward({x0 + (i + 0.5) * (x1 - x0) / nx, y});
          const int col = static_cast<int>(std::floor(stored.x / im.mag));
          const int from_top = source.height() - 1 - static_cast<int>(std::floor(stored.y / im.mag));
          if (col >= 0 && col < source.width() && from_top >= 0 && from_top < source.height())
            row[i] = reinterpret_cast<const QRgb*>(source.constScanLine(from_top))[col];
        }
      }
      pixmap = new QGraphicsPixmapItem(QPixmap::fromImage(warped));
      pixmap->setTransform(QTransform((x1 - x0) / nx, 0, 0, -(y1 - y0) / ny, x0, y1));
    }
    pixmap->setTransformationMode(Qt::SmoothTransformation);
    if (im.domain.size() >= 3) {
      // Only the image's domain shows (RECONSTRUCT's domain contour, in section coordinates).
      QPainterPath domain;
      domain.moveTo(im.domain[0].x, im.domain[0].y);
      for (std::size_t i = 1; i < im.domain.size(); ++i) domain.lineTo(im.domain[i].x, im.domain[i].y);
      domain.closeSubpath();
      auto* clip = scene_->addPath(domain, Qt::NoPen, Qt::NoBrush);
      clip->setFlag(QGraphicsItem::ItemClipsChildrenToShape);
      clip->setZValue(-1);
      pixmap->setParentItem(clip);
    } else {
      pixmap->setZValue(-1);
      scene_->addItem(pixmap);
    }
    ++images_drawn_;
  }
}

void SectionView::rebuild() {
  scene_->clear();
  images_drawn_ = 0;
  if (!series_ || current_ < 0) return;
  const Section& sec = series_->sections[static_cast<std::size_t>(current_)];
  if (images_shown_) add_section_images(sec);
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
  if (selected_contour_ >= 0 && static_cast<std::size_t>(selected_contour_) < sec.contours.size()) {
    const Contour& c = sec.contours[static_cast<std::size_t>(selected_contour_)];
    if (c.points.size() >= 2) {
      QPainterPath path;
      path.moveTo(c.points[0].x, c.points[0].y);
      for (std::size_t i = 1; i < c.points.size(); ++i) path.lineTo(c.points[i].x, c.points[i].y);
      if (c.closed) path.closeSubpath();
      auto* item = scene_->addPath(path);
      QPen pen(QColor(255, 255, 255), 2.0, Qt::DashLine);
      pen.setCosmetic(true);
      item->setPen(pen);
      item->setZValue(2);  // over the traces and the diagram; no name, so clicks pass through
    }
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

void SectionView::set_selected_contour(int contour) {
  selected_contour_ = contour;
  rebuild();
}

void SectionView::click_at(QPointF p) {
  if (!series_ || current_ < 0) return;
  // The innermost closed trace under the point (of any object: a hole's trace too), else the
  // nearest open trace within a few pixels; its object is selected with it.
  const Section& sec = series_->sections[static_cast<std::size_t>(current_)];
  const Vec2 q{p.x(), p.y()};
  int chosen = -1;
  double chosen_area = 0;
  for (std::size_t i = 0; i < sec.contours.size(); ++i) {
    const Contour& c = sec.contours[i];
    if (hidden_.count(c.name) || !c.closed || c.points.size() < 3) continue;
    const double area = std::abs(c.signed_area());
    if (point_in_ring(q, c.points) && (chosen < 0 || area < chosen_area)) chosen = static_cast<int>(i), chosen_area = area;
  }
  if (chosen < 0) {
    const double tolerance = 4.0 / std::max(1e-300, std::abs(transform().m11()));  // 4 pixels
    double chosen_gap = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < sec.contours.size(); ++i) {
      const Contour& c = sec.contours[i];
      if (hidden_.count(c.name) || c.closed) continue;
      for (std::size_t a = 0; a + 1 < c.points.size(); ++a) {
        const Vec2 u = c.points[a], d = c.points[a + 1] - c.points[a];
        const double l2 = d.x * d.x + d.y * d.y;
        const double t = l2 > 0 ? std::clamp(((q.x - u.x) * d.x + (q.y - u.y) * d.y) / l2, 0.0, 1.0) : 0.0;
        const double gap = std::hypot(u.x + t * d.x - q.x, u.y + t * d.y - q.y);
        if (gap <= tolerance && gap < chosen_gap) chosen = static_cast<int>(i), chosen_gap = gap;
      }
    }
  }
  if (chosen < 0) return;
  emit object_clicked(QString::fromStdString(sec.contours[static_cast<std::size_t>(chosen)].name));
  set_selected_contour(chosen);
  emit contour_clicked(current_, chosen);
}

void SectionView::mousePressEvent(QMouseEvent* e) {
  if (e->button() == Qt::LeftButton) {
    click_at(mapToScene(e->pos()));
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
