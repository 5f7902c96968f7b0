#include "main_window.h"

#include <QAction>
#include <QApplication>
#include <QDockWidget>
#include <QDragEnterEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QFontDatabase>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QMenuBar>
#include <QMessageBox>
#include <QMimeData>
#include <QPlainTextEdit>
#include <QRegularExpression>
#include <QSettings>
#include <QSlider>
#include <QSpinBox>
#include <QSplitter>
#include <QStatusBar>
#include <QToolBar>
#include <QTreeWidget>

#include "io/readers.h"
#include "ops/info.h"
#include "ops/reconstruct.h"
#include "section_view.h"
#include "task_runner.h"
#include "view3d.h"

namespace um::ui {

namespace {
constexpr int kIdRole = Qt::UserRole + 1;
const char* kFileFilter =
    "Series (*.ser *.jser *.xml *.xml.gz *.nrrd *.nhdr *.h5 *.hdf5 *.tif *.tiff);;"
    "RECONSTRUCT (*.ser);;PyReconstruct (*.jser);;TrakEM2 (*.xml *.xml.gz);;"
    "Label volumes (*.nrrd *.nhdr *.h5 *.hdf5 *.tif *.tiff);;All files (*)";
}  // namespace

MainWindow::MainWindow() : tasks_(new TaskRunner(this)) {
  setWindowTitle("Ultramesh");
  setAcceptDrops(true);
  resize(1500, 900);

  section_view_ = new SectionView;
  view3d_ = new View3D;
  auto* splitter = new QSplitter;
  splitter->addWidget(section_view_);
  splitter->addWidget(view3d_);
  splitter->setSizes({750, 750});
  setCentralWidget(splitter);

  // Object list with a name filter.
  auto* list_panel = new QWidget;
  auto* list_layout = new QVBoxLayout(list_panel);
  list_layout->setContentsMargins(2, 2, 2, 2);
  filter_ = new QLineEdit;
  filter_->setPlaceholderText(tr("Filter objects (wildcards: d0*, *spine*)"));
  filter_->setClearButtonEnabled(true);
  objects_ = new QTreeWidget;
  objects_->setColumnCount(4);
  objects_->setHeaderLabels({tr("Object"), tr("Contours"), tr("Sections"), tr("Open traces")});
  objects_->setRootIsDecorated(false);
  objects_->setSelectionMode(QAbstractItemView::ExtendedSelection);
  objects_->setSortingEnabled(true);
  objects_->sortByColumn(0, Qt::AscendingOrder);
  objects_->setHeaderLabels({tr("Object"), tr("Contours"), tr("Sections"), tr("Lines")});
  objects_->header()->setStretchLastSection(false);
  objects_->header()->setSectionResizeMode(0, QHeaderView::Stretch);
  for (int c = 1; c < 4; ++c) objects_->header()->setSectionResizeMode(c, QHeaderView::ResizeToContents);
  objects_->header()->setMinimumSectionSize(40);
  list_panel->setMinimumWidth(380);
  list_layout->addWidget(filter_);
  list_layout->addWidget(objects_);
  auto* dock = new QDockWidget(tr("Objects"), this);
  dock->setObjectName("objects");
  dock->setWidget(list_panel);
  addDockWidget(Qt::LeftDockWidgetArea, dock);

  info_ = new QPlainTextEdit;
  info_->setReadOnly(true);
  info_->setFont(QFontDatabase::systemFont(QFontDatabase::FixedFont));
  auto* info_dock = new QDockWidget(tr("Series"), this);
  info_dock->setObjectName("series");
  info_dock->setWidget(info_);
  addDockWidget(Qt::LeftDockWidgetArea, info_dock);

  // Section navigation.
  auto* nav = addToolBar(tr("Sections"));
  nav->setObjectName("sections");
  nav->addWidget(new QLabel(tr(" Section ")));
  section_box_ = new QSpinBox;
  section_box_->setKeyboardTracking(false);
  nav->addWidget(section_box_);
  slider_ = new QSlider(Qt::Horizontal);
  slider_->setMinimumWidth(400);
  nav->addWidget(slider_);
  connect(slider_, &QSlider::valueChanged, this, [this](int v) { go_to_section(v); });
  connect(section_box_, qOverload<int>(&QSpinBox::valueChanged), this, [this](int index) {
    const Series& s = doc_.series();
    for (std::size_t i = 0; i < s.sections.size(); ++i)
      if (s.sections[i].index == index) go_to_section(static_cast<int>(i));
  });
  auto* prev = new QAction(tr("Previous section"), this);
  prev->setShortcut(QKeySequence(Qt::Key_PageDown));
  connect(prev, &QAction::triggered, this, [this] { go_to_section(slider_->value() - 1); });
  auto* next = new QAction(tr("Next section"), this);
  next->setShortcut(QKeySequence(Qt::Key_PageUp));
  connect(next, &QAction::triggered, this, [this] { go_to_section(slider_->value() + 1); });
  addAction(prev);
  addAction(next);

  status_ = new QLabel;
  statusBar()->addWidget(status_, 1);

  connect(filter_, &QLineEdit::textChanged, this, [this] { refresh_object_list(); });
  connect(objects_, &QTreeWidget::itemSelectionChanged, this, [this] {
    const auto items = objects_->selectedItems();
    section_view_->set_selected_object(items.isEmpty() ? std::string() : items.front()->text(0).toStdString());
  });
  connect(section_view_, &SectionView::object_clicked, this, [this](const QString& name) {
    for (int i = 0; i < objects_->topLevelItemCount(); ++i) {
      QTreeWidgetItem* it = objects_->topLevelItem(i);
      if (it->text(0) == name) {
        objects_->setCurrentItem(it);
        objects_->scrollToItem(it);
      }
    }
    status_->setText(tr("Selected %1").arg(name));
  });
  connect(view3d_, &View3D::contour_clicked, this, [this](int section, const QString& name) {
    go_to_section(section);
    section_view_->set_selected_object(name.toStdString());
    status_->setText(tr("Picked %1 on section %2").arg(name).arg(doc_.series().sections[section].index));
  });

  doc_.add_listener([this](std::uint32_t mask) { on_document_changed(mask); });
  build_menus();
}

void MainWindow::build_menus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  QAction* open = file->addAction(tr("&Open..."), this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, tr("Open series"), QString(), kFileFilter);
    if (!path.isEmpty()) open_path(path);
  });
  open->setShortcut(QKeySequence::Open);
  recent_menu_ = file->addMenu(tr("Open &Recent"));
  refresh_recent_menu();
  file->addSeparator();
  QAction* quit = file->addAction(tr("&Quit"), qApp, &QApplication::closeAllWindows);
  quit->setShortcut(QKeySequence::Quit);

  QMenu* edit = menuBar()->addMenu(tr("&Edit"));
  undo_ = edit->addAction(tr("&Undo"), this, [this] { doc_.undo(); });
  undo_->setShortcut(QKeySequence::Undo);
  redo_ = edit->addAction(tr("&Redo"), this, [this] { doc_.redo(); });
  redo_->setShortcut(QKeySequence::Redo);
  undo_->setEnabled(false);
  redo_->setEnabled(false);

  QMenu* objects = menuBar()->addMenu(tr("&Objects"));
  QAction* hide = objects->addAction(tr("&Hide selected"), this, [this] { set_visibility_of_selected(false); });
  hide->setShortcut(QKeySequence(Qt::CTRL | Qt::Key_H));
  QAction* show = objects->addAction(tr("&Show selected"), this, [this] { set_visibility_of_selected(true); });
  show->setShortcut(QKeySequence(Qt::CTRL | Qt::SHIFT | Qt::Key_H));

  QMenu* surfaces = menuBar()->addMenu(tr("&Surfaces"));
  surfaces->addAction(tr("&Reconstruct all objects"), this, [this] { reconstruct_surfaces(); },
                      QKeySequence(Qt::CTRL | Qt::Key_R));

  QMenu* view = menuBar()->addMenu(tr("&View"));
  view->addAction(tr("&Fit section"), this, [this] { section_view_->fit_all(); }, QKeySequence(Qt::Key_F));
  view->addAction(tr("&Reset 3-D camera"), this, [this] { view3d_->reset_camera(); }, QKeySequence(Qt::Key_R));

  QMenu* help = menuBar()->addMenu(tr("&Help"));
  help->addAction(tr("&About Ultramesh"), this, [this] {
    QMessageBox::about(this, tr("About Ultramesh"),
                       tr("<b>Ultramesh 0.1</b><p>Analysis-ready models from serial-section tracings "
                          "(after J. M. Edwards, VolRoverN, 2013).</p><p>GPL-3.0-or-later.</p>"));
  });
}

void MainWindow::open_path(const QString& path, std::function<void()> then) {
  auto result = std::make_shared<Series>();
  const std::string p = path.toStdString();
  tasks_->run(tr("Opening %1").arg(QFileInfo(path).fileName()),
              [result, p](Progress& progress) { *result = read_any(p, progress); },
              [this, result, path, then](const QString& error) {
                if (error == "cancelled") {
                  status_->setText(tr("Opening cancelled; nothing changed"));
                  return;
                }
                if (!error.isEmpty()) {
                  QMessageBox::warning(this, tr("Cannot open"), error);
                  return;
                }
                doc_.reset(std::move(*result));
                QSettings settings;
                QStringList recent = settings.value("recent").toStringList();
                recent.removeAll(path);
                recent.prepend(path);
                while (recent.size() > 10) recent.removeLast();
                settings.setValue("recent", recent);
                refresh_recent_menu();
                setWindowTitle(QString("Ultramesh - %1").arg(QFileInfo(path).fileName()));
                const Series& s = doc_.series();
                status_->setText(tr("Opened %1: %2 sections, %3 skipped items (see Series panel)")
                                     .arg(path).arg(s.sections.size()).arg(s.skipped.size()));
                if (then) then();
              });
}

void MainWindow::reconstruct_surfaces(std::function<void()> then) {
  auto snapshot = doc_.snapshot();
  auto result = std::make_shared<ops::ReconstructResult>();
  tasks_->run(tr("Reconstructing surfaces"),
              [snapshot, result](Progress& progress) {
                *result = ops::reconstruct(*snapshot->series, ops::ReconstructOptions{}, progress);
              },
              [this, result, then](const QString& error) {
                if (error == "cancelled") {
                  status_->setText(tr("Reconstruction cancelled; nothing changed"));
                  return;
                }
                if (!error.isEmpty()) {
                  QMessageBox::warning(this, tr("Reconstruction failed"), error);
                  return;
                }
                DocumentState next = doc_.state();
                std::map<std::string, const ops::ObjectReport*> by_name;
                for (const auto& r : result->objects) by_name[r.name] = &r;
                int certified = 0, failed = 0;
                for (auto& [id, obj] : next.objects) {
                  auto it = by_name.find(obj->name);
                  if (it == by_name.end()) continue;
                  auto copy = std::make_shared<Object>(*obj);
                  const ops::ObjectReport& r = *it->second;
                  copy->mesh = r.tiled.failed ? nullptr : std::make_shared<const SurfaceMesh>(r.tiled.mesh);
                  (r.certified() ? certified : failed)++;
                  obj = copy;
                }
                doc_.commit(std::move(next), kChangeMeshes, "reconstruct surfaces");
                status_->setText(tr("Reconstructed %1 objects: %2 certified, %3 not certified (Edit > Undo removes them)")
                                     .arg(result->objects.size()).arg(certified).arg(failed));
                if (then) then();
              });
}

void MainWindow::refresh_recent_menu() {
  recent_menu_->clear();
  const QStringList recent = QSettings().value("recent").toStringList();
  for (const QString& r : recent) recent_menu_->addAction(r, this, [this, r] { open_path(r); });
  recent_menu_->setEnabled(!recent.isEmpty());
}

std::set<std::string> MainWindow::hidden_names() const {
  std::set<std::string> hidden;
  for (const auto& [id, o] : doc_.state().objects)
    if (!o->visible) hidden.insert(o->name);
  return hidden;
}

void MainWindow::set_visibility_of_selected(bool visible) {
  DocumentState next = doc_.state();
  int changed = 0;
  for (QTreeWidgetItem* it : objects_->selectedItems()) {
    const ObjectId id = it->data(0, kIdRole).toULongLong();
    auto found = next.objects.find(id);
    if (found == next.objects.end() || found->second->visible == visible) continue;
    auto copy = std::make_shared<Object>(*found->second);
    copy->visible = visible;
    found->second = copy;
    ++changed;
  }
  if (changed)
    doc_.commit(std::move(next), kChangeObjects,
                (visible ? "show " : "hide ") + std::to_string(changed) + " object(s)");
}

void MainWindow::on_document_changed(std::uint32_t mask) {
  const Series& s = doc_.series();
  if (mask & kChangeSeries) {
    auto series = doc_.state().series;
    section_view_->set_series(series);
    view3d_->set_series(series);
    slider_->blockSignals(true);
    slider_->setRange(0, std::max<int>(0, static_cast<int>(s.sections.size()) - 1));
    slider_->setValue(0);
    slider_->blockSignals(false);
    section_box_->blockSignals(true);
    section_box_->setRange(s.sections.empty() ? 0 : s.sections.front().index,
                           s.sections.empty() ? 0 : s.sections.back().index);
    section_box_->setValue(s.sections.empty() ? 0 : s.sections.front().index);
    section_box_->blockSignals(false);
    info_->setPlainText(QString::fromStdString(ops::info_text(s, 200)));
  }
  if (mask & (kChangeMeshes | kChangeObjects | kChangeSeries)) {
    std::vector<std::tuple<std::string, Color, std::shared_ptr<const SurfaceMesh>>> surfaces;
    for (const auto& [id, o] : doc_.state().objects)
      if (o->mesh && o->visible) surfaces.emplace_back(o->name, o->color, o->mesh);
    view3d_->set_surfaces(surfaces);
  }
  if (mask & kChangeObjects) {
    const auto hidden = hidden_names();
    section_view_->set_hidden_objects(hidden);
    view3d_->set_hidden_objects(hidden);
    refresh_object_list();
  }
  undo_->setEnabled(doc_.can_undo());
  redo_->setEnabled(doc_.can_redo());
  undo_->setText(doc_.can_undo() ? tr("&Undo %1").arg(QString::fromStdString(doc_.undo_text())) : tr("&Undo"));
  redo_->setText(doc_.can_redo() ? tr("&Redo %1").arg(QString::fromStdString(doc_.redo_text())) : tr("&Redo"));
}

void MainWindow::refresh_object_list() {
  const QRegularExpression pattern(
      QRegularExpression::wildcardToRegularExpression(filter_->text().isEmpty() ? "*" : filter_->text()),
      QRegularExpression::CaseInsensitiveOption);
  objects_->setSortingEnabled(false);
  objects_->clear();
  for (const auto& [id, o] : doc_.state().objects) {
    const QString name = QString::fromStdString(o->name);
    if (!pattern.match(name).hasMatch()) continue;
    std::set<std::size_t> sections;
    for (const ContourRef& r : o->contours) sections.insert(r.section);
    auto* it = new QTreeWidgetItem;
    it->setText(0, name);
    it->setData(0, kIdRole, QVariant::fromValue<qulonglong>(id));
    it->setData(1, Qt::DisplayRole, static_cast<int>(o->contours.size()));
    it->setData(2, Qt::DisplayRole, static_cast<int>(sections.size()));
    it->setData(3, Qt::DisplayRole, static_cast<int>(o->open_traces.size()));
    QPixmap swatch(12, 12);
    swatch.fill(QColor::fromRgbF(o->color.r, o->color.g, o->color.b));
    it->setIcon(0, QIcon(swatch));
    if (!o->visible) it->setForeground(0, QBrush(Qt::gray));
    objects_->addTopLevelItem(it);
  }
  objects_->setSortingEnabled(true);
}

void MainWindow::go_to_section(int position) {
  const Series& s = doc_.series();
  if (position < 0 || position >= static_cast<int>(s.sections.size())) return;
  section_view_->show_section(position);
  view3d_->set_current_section(position);
  slider_->blockSignals(true);
  slider_->setValue(position);
  slider_->blockSignals(false);
  section_box_->blockSignals(true);
  section_box_->setValue(s.sections[static_cast<std::size_t>(position)].index);
  section_box_->blockSignals(false);
}

void MainWindow::dragEnterEvent(QDragEnterEvent* e) {
  if (e->mimeData()->hasUrls()) e->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* e) {
  const auto urls = e->mimeData()->urls();
  if (!urls.isEmpty() && urls.front().isLocalFile()) open_path(urls.front().toLocalFile());
}

}  // namespace um::ui
