// Widget tests (QTest, QT_QPA_PLATFORM=offscreen): the section view places a section's image by
// its transform and magnification, under the traces, affine or polynomial; an unreadable image
// is said once and the traces still show.
#include <QImage>
#include <QSignalSpy>
#include <QTemporaryDir>
#include <QtTest>

#include <memory>

#include "model/series.h"
#include "section_view.h"

using namespace um;

namespace {

constexpr int kWidth = 64, kHeight = 48;
constexpr int kBlockColumn = 40, kBlockRowFromTop = 10;  // a white 3x3 block's top-left pixel

/// A black image with one white 3x3 block, written as PNG.
QString write_image(const QString& dir) {
  QImage image(kWidth, kHeight, QImage::Format_RGB32);
  image.fill(Qt::black);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) image.setPixel(kBlockColumn + c, kBlockRowFromTop + r, qRgb(255, 255, 255));
  const QString path = dir + "/section image.png";
  image.save(path);
  return path;
}

/// One section: the image and a large triangle trace around it (which fixes the view's fit),
/// and the section point where the block's centre must appear.
std::shared_ptr<Series> series_with_image(const QString& src, const SectionTransform& transform, Vec2* block_centre) {
  auto series = std::make_shared<Series>();
  series->name = "image test";
  Section s;
  s.index = 1;
  SectionImage im;
  im.src = src.toStdString();
  im.mag = 0.5;
  im.transform = transform;
  s.images.push_back(im);
  // The block's centre in RECONSTRUCT's pixel coordinates (rows counted up from the bottom).
  const Vec2 pixel{kBlockColumn + 1.5, kHeight - (kBlockRowFromTop + 1.5)};
  *block_centre = im.pixel_to_section(pixel);
  Vec2 lo{1e9, 1e9}, hi{-1e9, -1e9};
  for (const Vec2 p : {im.pixel_to_section({0, 0}), im.pixel_to_section({double(kWidth), 0}),
                       im.pixel_to_section({0, double(kHeight)}), im.pixel_to_section({double(kWidth), double(kHeight)})})
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)}, hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
  Contour c;
  c.name = "around";
  c.border = c.fill = Color{0.2f, 0.4f, 1.0f};
  c.points = {{lo.x - 1, lo.y - 1}, {hi.x + 1, lo.y - 1}, {0.5 * (lo.x + hi.x), hi.y + 1}};
  s.contours.push_back(c);
  series->sections.push_back(s);
  return series;
}

int brightness(QRgb c) { return (qRed(c) + qGreen(c) + qBlue(c)) / 3; }

}  // namespace

class SectionViewTest : public QObject {
  Q_OBJECT

  /// Shows the series and checks that the block appears where its section point maps to, and
  /// that the image is dark a few pixels off it.
  void check_block_placement(const SectionTransform& transform) {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    Vec2 centre;
    auto series = series_with_image(write_image(dir.path()), transform, &centre);
    ui::SectionView view;
    view.resize(500, 500);
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    view.set_series(series);
    view.show_section(0);
    view.fit_all();
    QCOMPARE(view.images_drawn(), 1);
    const QImage shot = view.viewport()->grab().toImage();
    const QPoint at = view.mapFromScene(centre.x, centre.y);
    QVERIFY2(shot.rect().contains(at), "the block's place is off the view");
    QVERIFY2(brightness(shot.pixel(at)) > 140,
             qPrintable(QString("no white block at (%1, %2): brightness %3").arg(at.x()).arg(at.y()).arg(brightness(shot.pixel(at)))));
    // The block is 1.5 image pixels of 0.5 units around the centre: well off it, the image is black.
    const QPoint off = view.mapFromScene(centre.x + 4.0, centre.y + 4.0);
    QVERIFY2(brightness(shot.pixel(off)) < 110, "the image is bright where it is black");
    // Turned off, the block is gone.
    view.set_images_shown(false);
    QCOMPARE(view.images_drawn(), 0);
    QVERIFY(brightness(view.viewport()->grab().toImage().pixel(at)) < 110);
  }

 private slots:
  void affineImageIsPlacedByItsTransform() {
    // Rotated, sheared, scaled and shifted.
    check_block_placement(SectionTransform::affine(0.3, 1.1, 0.2, -0.4, -0.1, 0.9));
  }

  void polynomialImageIsResampledInPlace() {
    SectionTransform t = SectionTransform::affine(0.3, 1.05, 0.1, -0.4, -0.05, 0.95);
    t.dim = 6;
    t.a[3] = 0.002, t.a[4] = 0.001, t.b[5] = 0.0015;  // x y, x x, y y terms
    QVERIFY(!t.is_affine());
    check_block_placement(t);
  }

  void unreadableImageIsSaidOnceAndTracesStay() {
    Vec2 centre;
    auto series = series_with_image("/nonexistent/folder/image.tif", SectionTransform::identity(), &centre);
    ui::SectionView view;
    QSignalSpy problems(&view, &ui::SectionView::image_problem);
    view.resize(300, 300);
    view.set_series(series);
    view.show_section(0);
    view.show_section(0);  // again: said once
    QCOMPARE(problems.count(), 1);
    QVERIFY(problems.front().at(0).toString().contains("image.tif"));
    QCOMPARE(view.images_drawn(), 0);
    QVERIFY(!view.scene()->items().isEmpty());  // the trace
  }

  void aClickSelectsTheInnermostTraceOrTheNearestOpenOne() {
    auto series = std::make_shared<Series>();
    Section sec;
    sec.index = 7;
    auto square = [](double lo, double hi) { return std::vector<Vec2>{{lo, lo}, {hi, lo}, {hi, hi}, {lo, hi}}; };
    Contour outer, inner, other, line;
    outer.name = inner.name = "cell";
    outer.points = square(0, 10);
    inner.points = square(4, 6);  // an island of the same object inside it
    other.name = "neighbour";
    other.points = square(12, 14);
    line.name = "axon";
    line.closed = false;
    line.points = {{0, 16}, {14, 16}};
    sec.contours = {outer, inner, other, line};
    series->sections.push_back(sec);
    ui::SectionView view;
    view.resize(400, 400);
    view.show();
    QVERIFY(QTest::qWaitForWindowExposed(&view));
    view.set_series(series);
    view.show_section(0);
    view.fit_all();
    QSignalSpy objects(&view, &ui::SectionView::object_clicked);
    QSignalSpy contours(&view, &ui::SectionView::contour_clicked);
    view.click_at({5, 5});
    QCOMPARE(view.selected_contour(), 1);  // the inner square, not the outer
    view.click_at({2, 2});
    QCOMPARE(view.selected_contour(), 0);
    view.click_at({13, 13});
    QCOMPARE(view.selected_contour(), 2);
    QCOMPARE(objects.back().at(0).toString(), QString("neighbour"));
    view.click_at({7, 16.01});  // within a few pixels of the open trace
    QCOMPARE(view.selected_contour(), 3);
    QCOMPARE(objects.back().at(0).toString(), QString("axon"));
    QCOMPARE(contours.count(), 4);
    view.show_section(0);  // the same section: the selection stays
    QCOMPARE(view.selected_contour(), 3);
  }

  void relativeImagePathsStartFromTheSeriesFolder() {
    QTemporaryDir dir;
    QVERIFY(dir.isValid());
    write_image(dir.path());
    Vec2 centre;
    auto series = series_with_image("section image.png", SectionTransform::identity(), &centre);
    series->source_path = (dir.path() + "/test.ser").toStdString();
    ui::SectionView view;
    view.resize(300, 300);
    view.set_series(series);
    view.show_section(0);
    QCOMPARE(view.images_drawn(), 1);
  }
};

QTEST_MAIN(SectionViewTest)
#include "test_section_view.moc"
