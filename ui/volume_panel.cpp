#include "volume_panel.h"

#include <QCheckBox>
#include <QComboBox>
#include <QDoubleSpinBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QMouseEvent>
#include <QPainter>
#include <QPainterPath>
#include <QSlider>
#include <QVBoxLayout>

#include <algorithm>
#include <cmath>

namespace um::ui {

Color TransferFunction::color(double value) const {
  const double t = hi > lo ? std::clamp((value - lo) / (hi - lo), 0.0, 1.0) : 0.5;
  switch (colormap) {
    case 1:
      return {static_cast<float>(t), static_cast<float>(t), static_cast<float>(t)};
    case 2:
      return Color::from_hsv(0.7 * (1 - t), 0.9, 1.0);
    default: {
      // Blue below 0, white at 0, red above (0 is where lo..hi crosses it, else the middle).
      const double zero = lo < 0 && hi > 0 ? -lo / (hi - lo) : 0.5;
      if (t < zero) {
        const double s = t / zero;
        return {static_cast<float>(0.2 + 0.8 * s), static_cast<float>(0.3 + 0.7 * s), 1.0f};
      }
      const double s = zero < 1 ? (t - zero) / (1 - zero) : 0;
      return {1.0f, static_cast<float>(1 - 0.8 * s), static_cast<float>(1 - 0.85 * s)};
    }
  }
}

TransferFunctionEditor::TransferFunctionEditor(QWidget* parent) : QWidget(parent) {
  setMinimumHeight(120);
  setMouseTracking(false);
  setToolTip(tr("Opacity ramp over the value range: drag the points; drag the triangles under the colour strip to "
                "stretch the colour map. The curves are the contour spectrum: "
                "area (green), volume below (blue) and gradient integral (orange) against the value. "
                "Double-click to move the isovalue."));
}

void TransferFunctionEditor::set_range(double lo, double hi, std::shared_ptr<const ContourSpectrum> spectrum,
                                       bool signed_distance) {
  tf_.lo = range_lo_ = lo;
  tf_.hi = range_hi_ = hi > lo ? hi : lo + 1;
  spectrum_ = std::move(spectrum);
  const double w = tf_.hi - tf_.lo;
  if (signed_distance && lo < 0 && hi > 0) {
    // Opaque inside, fading out across the surface: the objects' interiors as a cloud.
    const double band = std::min(-lo, hi) * 0.15;
    tf_.opacity = {{lo, 0.35}, {-band, 0.25}, {0, 0.05}, {band, 0.0}, {hi, 0.0}};
    tf_.colormap = 0;
  } else {
    tf_.opacity = {{lo, 0.0}, {lo + 0.4 * w, 0.0}, {lo + 0.8 * w, 0.3}, {tf_.hi, 0.6}};
    tf_.colormap = 1;
  }
  update();
  emit changed();
}

void TransferFunctionEditor::set_isovalue(double v) {
  isovalue_ = v;
  update();
}

void TransferFunctionEditor::set_colormap(int map) {
  tf_.colormap = map;
  update();
  emit changed();
}

QRectF TransferFunctionEditor::plot() const { return QRectF(6, 6, width() - 12, height() - 30); }
double TransferFunctionEditor::value_at(double x) const {
  const QRectF p = plot();
  return range_lo_ + (x - p.left()) / p.width() * (range_hi_ - range_lo_);
}
double TransferFunctionEditor::x_of(double v) const {
  const QRectF p = plot();
  return p.left() + (v - range_lo_) / (range_hi_ - range_lo_) * p.width();
}

void TransferFunctionEditor::paintEvent(QPaintEvent*) {
  QPainter g(this);
  g.setRenderHint(QPainter::Antialiasing);
  const QRectF p = plot();
  // The colour map as a strip under the plot.
  for (int x = static_cast<int>(p.left()); x < static_cast<int>(p.right()); ++x) {
    const Color c = tf_.color(value_at(x + 0.5));
    g.setPen(QColor::fromRgbF(c.r, c.g, c.b));
    g.drawLine(QPointF(x + 0.5, p.bottom() + 4), QPointF(x + 0.5, p.bottom() + 14));
  }
  // The colour map's ends: handles under the strip.
  g.setPen(Qt::black);
  g.setBrush(Qt::white);
  for (double v : {tf_.lo, tf_.hi}) {
    const double x = x_of(v);
    const QPointF tri[3] = {{x, p.bottom() + 15}, {x - 5, p.bottom() + 23}, {x + 5, p.bottom() + 23}};
    g.drawPolygon(tri, 3);
  }
  g.setBrush(Qt::NoBrush);  // the curves and the ramp are lines, not filled shapes
  g.fillRect(p, QColor(250, 250, 250));
  g.setPen(QColor(180, 180, 180));
  g.drawRect(p);
  if (spectrum_ && !spectrum_->values.empty()) {
    auto curve = [&](const std::vector<double>& y, QColor colour, double width = 1.2) {
      const double top = *std::max_element(y.begin(), y.end());
      if (!(top > 0)) return;
      QPainterPath path;
      for (std::size_t i = 0; i < y.size(); ++i) {
        const QPointF q(x_of(spectrum_->values[i]), p.bottom() - y[i] / top * p.height());
        if (i == 0) path.moveTo(q);
        else path.lineTo(q);
      }
      g.setPen(QPen(colour, width));
      g.drawPath(path);
    };
    curve(spectrum_->area, QColor(40, 150, 60), 3.0);
    curve(spectrum_->volume, QColor(50, 90, 200));
    curve(spectrum_->gradient, QColor(230, 130, 20));  // over the area where |grad f| = 1 (a distance)
  }
  // The opacity ramp and its points.
  QPainterPath ramp;
  for (std::size_t i = 0; i < tf_.opacity.size(); ++i) {
    const QPointF q(x_of(tf_.opacity[i].value), p.bottom() - tf_.opacity[i].opacity * p.height());
    if (i == 0) ramp.moveTo(q);
    else ramp.lineTo(q);
  }
  g.setPen(QPen(Qt::black, 1.5));
  g.setBrush(Qt::NoBrush);
  g.drawPath(ramp);
  g.setBrush(Qt::white);
  for (const auto& pt : tf_.opacity)
    g.drawEllipse(QPointF(x_of(pt.value), p.bottom() - pt.opacity * p.height()), 4, 4);
  // The isovalue.
  g.setPen(QPen(QColor(200, 0, 160), 1.5, Qt::DashLine));
  g.drawLine(QPointF(x_of(isovalue_), p.top()), QPointF(x_of(isovalue_), p.bottom()));
}

void TransferFunctionEditor::mousePressEvent(QMouseEvent* e) {
  const QRectF p = plot();
  dragging_ = -1;
  dragging_colour_ = -1;
  if (e->pos().y() > p.bottom() + 2) {  // the colour strip: its nearer end follows the mouse
    const double dl = std::abs(e->pos().x() - x_of(tf_.lo)), dh = std::abs(e->pos().x() - x_of(tf_.hi));
    if (std::min(dl, dh) < 10) dragging_colour_ = dl <= dh ? 0 : 1;
    return;
  }
  for (std::size_t i = 0; i < tf_.opacity.size(); ++i) {
    const QPointF q(x_of(tf_.opacity[i].value), p.bottom() - tf_.opacity[i].opacity * p.height());
    if (std::hypot(q.x() - e->pos().x(), q.y() - e->pos().y()) < 8) dragging_ = static_cast<int>(i);
  }
  if (dragging_ < 0 && (e->modifiers() & Qt::ShiftModifier)) emit isovalue_picked(value_at(e->pos().x()));
}

void TransferFunctionEditor::mouseMoveEvent(QMouseEvent* e) {
  if (dragging_colour_ >= 0) {
    const double v = std::clamp(value_at(e->pos().x()), range_lo_, range_hi_);
    const double gap = 1e-3 * (range_hi_ - range_lo_);
    if (dragging_colour_ == 0) tf_.lo = std::min(v, tf_.hi - gap);
    else tf_.hi = std::max(v, tf_.lo + gap);
    update();
    emit changed();
    return;
  }
  if (dragging_ < 0) return;
  const QRectF p = plot();
  auto& pt = tf_.opacity[static_cast<std::size_t>(dragging_)];
  // Points keep their order; the first and last stay at the ends of the range.
  const bool end = dragging_ == 0 || dragging_ + 1 == static_cast<int>(tf_.opacity.size());
  if (!end) {
    const double lo = tf_.opacity[static_cast<std::size_t>(dragging_ - 1)].value;
    const double hi = tf_.opacity[static_cast<std::size_t>(dragging_ + 1)].value;
    pt.value = std::clamp(value_at(e->pos().x()), lo, hi);
  }
  pt.opacity = std::clamp((p.bottom() - e->pos().y()) / p.height(), 0.0, 1.0);
  update();
  emit changed();
}

void TransferFunctionEditor::mouseReleaseEvent(QMouseEvent*) {
  dragging_ = -1;
  dragging_colour_ = -1;
}

void TransferFunctionEditor::mouseDoubleClickEvent(QMouseEvent* e) { emit isovalue_picked(value_at(e->pos().x())); }

VolumePanel::VolumePanel(QWidget* parent) : QWidget(parent) {
  auto* layout = new QVBoxLayout(this);
  summary_ = new QLabel(tr("No volume. Volume > Signed distance of the surfaces, or Volume > Open."));
  summary_->setWordWrap(true);
  layout->addWidget(summary_);
  auto* row = new QHBoxLayout;
  show_iso_ = new QCheckBox(tr("Isosurface at"));
  show_iso_->setChecked(true);
  slider_ = new QSlider(Qt::Horizontal);
  slider_->setRange(0, 1000);
  value_ = new QDoubleSpinBox;
  value_->setDecimals(5);
  value_->setKeyboardTracking(false);
  row->addWidget(show_iso_);
  row->addWidget(value_);
  layout->addLayout(row);
  layout->addWidget(slider_);
  iso_summary_ = new QLabel;
  iso_summary_->setWordWrap(true);
  layout->addWidget(iso_summary_);
  auto* row2 = new QHBoxLayout;
  show_volume_ = new QCheckBox(tr("Volume rendering"));
  colormap_ = new QComboBox;
  colormap_->addItems({tr("Distance (blue-white-red)"), tr("Greys"), tr("Rainbow")});
  row2->addWidget(show_volume_);
  row2->addWidget(colormap_, 1);
  layout->addLayout(row2);
  editor_ = new TransferFunctionEditor;
  layout->addWidget(editor_, 1);
  auto* row3 = new QHBoxLayout;
  row3->addWidget(new QLabel(tr("Contour tree, branches shorter than")));
  persistence_ = new QDoubleSpinBox;
  persistence_->setRange(0, 50);
  persistence_->setDecimals(1);
  persistence_->setSingleStep(0.5);
  persistence_->setValue(2.0);
  persistence_->setSuffix(tr(" % of the range pruned"));
  persistence_->setKeyboardTracking(false);
  row3->addWidget(persistence_, 1);
  layout->addLayout(row3);
  tree_view_ = new ContourTreeView;
  layout->addWidget(tree_view_, 1);
  setEnabled(false);
  connect(persistence_, qOverload<double>(&QDoubleSpinBox::valueChanged), this,
          [this](double percent) { emit persistence_changed(percent / 100); });

  connect(slider_, &QSlider::valueChanged, this, [this](int s) {
    const double v = lo_ + (hi_ - lo_) * s / 1000.0;
    value_->blockSignals(true);
    value_->setValue(v);
    value_->blockSignals(false);
    editor_->set_isovalue(v);
    tree_view_->set_isovalue(v);
    emit isovalue_changed(v);
  });
  connect(value_, qOverload<double>(&QDoubleSpinBox::valueChanged), this, [this](double v) { set_isovalue(v); emit isovalue_changed(v); });
  connect(show_iso_, &QCheckBox::toggled, this, &VolumePanel::isosurface_toggled);
  connect(show_volume_, &QCheckBox::toggled, this, &VolumePanel::rendering_toggled);
  connect(colormap_, qOverload<int>(&QComboBox::currentIndexChanged), editor_, &TransferFunctionEditor::set_colormap);
  connect(editor_, &TransferFunctionEditor::changed, this, &VolumePanel::transfer_function_changed);
  connect(editor_, &TransferFunctionEditor::isovalue_picked, this, [this](double v) {
    set_isovalue(v);
    emit isovalue_changed(value_->value());
  });
}

void VolumePanel::set_volume(const QString& summary, double lo, double hi, std::shared_ptr<const ContourSpectrum> spectrum,
                             bool signed_distance) {
  lo_ = lo;
  hi_ = hi > lo ? hi : lo + 1;
  summary_->setText(summary);
  value_->blockSignals(true);
  value_->setRange(lo_, hi_);
  value_->setSingleStep((hi_ - lo_) / 200);
  value_->blockSignals(false);
  editor_->set_range(lo_, hi_, std::move(spectrum), signed_distance);
  colormap_->blockSignals(true);
  colormap_->setCurrentIndex(editor_->function().colormap);
  colormap_->blockSignals(false);
  setEnabled(true);
  set_isovalue(signed_distance && lo < 0 && hi > 0 ? 0.0 : 0.5 * (lo_ + hi_));
}

void VolumePanel::clear() {
  summary_->setText(tr("No volume."));
  iso_summary_->clear();
  setEnabled(false);
}

double VolumePanel::isovalue() const { return value_->value(); }

void VolumePanel::set_isovalue(double v) {
  v = std::clamp(v, lo_, hi_);
  value_->blockSignals(true);
  value_->setValue(v);
  value_->blockSignals(false);
  slider_->blockSignals(true);
  slider_->setValue(static_cast<int>(std::lround((v - lo_) / (hi_ - lo_) * 1000)));
  slider_->blockSignals(false);
  editor_->set_isovalue(v);
  tree_view_->set_isovalue(v);
}

double VolumePanel::persistence_fraction() const { return persistence_->value() / 100; }

bool VolumePanel::isosurface_shown() const { return show_iso_->isChecked(); }
void VolumePanel::set_isosurface_shown(bool on) {
  show_iso_->blockSignals(true);
  show_iso_->setChecked(on);
  show_iso_->blockSignals(false);
}
bool VolumePanel::rendering_shown() const { return show_volume_->isChecked(); }
void VolumePanel::set_rendering_shown(bool on) { show_volume_->setChecked(on); }
void VolumePanel::set_isosurface_summary(const QString& text) { iso_summary_->setText(text); }

}  // namespace um::ui
