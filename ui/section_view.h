#pragma once
// The 2-D view of one section: contours in object colours (filled translucent when closed),
// zoom with the wheel, pan by dragging, click to select an object, and a scale bar in series
// units. Coordinates are section coordinates, y up.
#include <QGraphicsView>
#include <QImage>
#include <QString>
#include <cstdint>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "model/series.h"

class QGraphicsScene;

namespace um::ui {

class SectionView : public QGraphicsView {
  Q_OBJECT
 public:
  explicit SectionView(QWidget* parent = nullptr);
  void set_series(std::shared_ptr<const Series> series);
  /// Shows the section at position `section` of Series::sections.
  void show_section(int section);
  int current_section() const { return current_; }
  void set_hidden_objects(std::set<std::string> hidden);
  void set_selected_object(const std::string& name);
  /// A section's generalized Voronoi diagram drawn over its contours: segments (section
  /// coordinates), each in the colour of one of the two cells it separates. Shown while the
  /// view shows section position `section`; none (or -1) hides it.
  struct Bisector {
    Vec2 a, b;
    Color color;
  };
  void set_bisectors(int section, std::vector<Bisector> bisectors);
  /// Whether the sections' images are drawn under the contours (View > Section images).
  void set_images_shown(bool shown);
  bool images_shown() const { return images_shown_; }
  /// Images drawn on the section shown, and images that could not be read (paths), so far.
  int images_drawn() const { return images_drawn_; }
  void fit_all();

  /// The contour selected in the section shown (index into its contours; -1 none): drawn dashed
  /// over the others.
  void set_selected_contour(int contour);
  int selected_contour() const { return selected_contour_; }
  /// A click at a point in section coordinates, as the mouse gives it (for scripts and tests).
  void click_at(QPointF section_point);

 signals:
  void object_clicked(QString name);
  /// A contour was clicked: the innermost closed contour of the clicked object under the
  /// cursor, or the nearest open trace within a few pixels (index into the section's contours).
  void contour_clicked(int section, int contour);
  /// An image of a section could not be read: its path and why (said once per path).
  void image_problem(QString path, QString why);

 protected:
  void wheelEvent(QWheelEvent* e) override;
  void mousePressEvent(QMouseEvent* e) override;
  void drawForeground(QPainter* painter, const QRectF& rect) override;

 private:
  void rebuild();
  std::shared_ptr<const Series> series_;
  QGraphicsScene* scene_;
  int current_ = -1;
  std::set<std::string> hidden_;
  std::string selected_;
  bool fitted_ = false;
  int bisector_section_ = -1;
  int selected_contour_ = -1;
  /// Section images: shown or not, read images by full path (the most recent few kept), the
  /// paths already reported unreadable, and the folder relative paths start from.
  bool images_shown_ = true;
  int images_drawn_ = 0;
  struct CachedImage {
    QImage image;
    std::uint64_t used = 0;
  };
  std::map<QString, CachedImage> image_cache_;
  std::uint64_t image_clock_ = 0;
  std::set<QString> image_failed_;
  QString image_folder_;
  /// The image at `path` (null when unreadable, said once through image_problem).
  QImage image_at(const QString& path);
  void add_section_images(const Section& section);
  std::vector<Bisector> bisectors_;
};

}  // namespace um::ui
