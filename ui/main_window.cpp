#include "main_window.h"

#include <QAction>
#include <QCheckBox>
#include <QComboBox>
#include <QDialog>
#include <QDialogButtonBox>
#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QVBoxLayout>
#include <QPushButton>
#include <QFile>
#include <QClipboard>
#include <QApplication>
#include <QDockWidget>
#include <QDragEnterEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QFontDatabase>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QInputDialog>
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
#include <QTime>
#include <QTimer>
#include <QTreeWidget>
#include <QCloseEvent>
#include <QDateTime>
#include <QDir>
#include <QTemporaryDir>
#include <QJsonDocument>
#include <QJsonObject>
#include <QSaveFile>
#include <QStandardPaths>
#include <QThreadPool>

#include <csignal>
#include <cerrno>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <cstdio>
#include <map>
#include <set>

#include "algo/forest_certificate.h"
#include "algo/geodesic_patch.h"
#include "io/readers.h"
#include "io/mdl_io.h"
#include "io/project_io.h"
#include "ops/cable.h"
#include "io/text_scan.h"
#include "ops/aligned_cells.h"
#include "ops/gvd.h"
#include "io/volume_io.h"
#include "volume_panel.h"
#include "ops/mesh_ops.h"
#include "ops/curate.h"
#include "ops/export.h"
#include "ops/info.h"
#include "core/errors.h"
#include "ops/blocks.h"
#include "ops/reconstruct.h"
#include "section_view.h"
#include "task_runner.h"
#include "view3d.h"

namespace um::ui {

namespace {
constexpr int kIdRole = Qt::UserRole + 1;
const char* kFileFilter =
    "Projects, series and surfaces (*.umproj *.ser *.jser *.xml *.xml.gz *.nrrd *.nhdr *.h5 *.hdf5 *.tif *.tiff *.obj *.off *.ply *.stl);;"
    "Ultramesh projects (*.umproj);;"
    "Surface meshes (*.obj *.off *.ply *.stl);;"
    "RECONSTRUCT (*.ser);;PyReconstruct (*.jser);;TrakEM2 (*.xml *.xml.gz);;"
    "Label volumes (*.nrrd *.nhdr *.h5 *.hdf5 *.tif *.tiff);;All files (*)";

/// The figures of a surface that was changed after reconstruction (improved or repaired): its
/// certificate and quality; the contours are no longer reproduced exactly, the deviation says
/// by how much when it was measured.
SurfaceFigures changed_surface_figures(const SurfaceMesh& mesh, const MeshCertificate& c, double contour_deviation) {
  SurfaceFigures f;
  f.measured = true;
  f.area = mesh.area();
  f.volume = mesh.signed_volume();
  f.genus = c.genus;
  f.components = c.components;
  f.triangles = mesh.num_triangles();
  f.certified = c.ok();
  f.problem = c.problems.empty() ? std::string() : c.problems.front();
  f.min_angle_deg = measure_quality(mesh).min_angle_deg;
  f.contour_deviation = contour_deviation;
  return f;
}

/// A report window: a note, a sortable table and a button that saves `text()` to a file.
/// The caller fills `table` and then calls show_table_window.
struct TableWindow {
  QDialog* dialog = nullptr;
  QTreeWidget* table = nullptr;
};

TableWindow table_window(QWidget* parent, const QString& title, const QString& note_text, const QStringList& headers,
                         const QString& export_label, const QString& file_name, const QString& filter,
                         std::function<std::string()> text) {
  TableWindow w;
  w.dialog = new QDialog(parent);
  w.dialog->setAttribute(Qt::WA_DeleteOnClose);
  w.dialog->setWindowTitle(title);
  auto* layout = new QVBoxLayout(w.dialog);
  auto* note = new QLabel(note_text);
  note->setWordWrap(true);
  layout->addWidget(note);
  w.table = new QTreeWidget;
  w.table->setRootIsDecorated(false);
  w.table->setColumnCount(headers.size());
  w.table->setHeaderLabels(headers);
  layout->addWidget(w.table);
  auto* buttons = new QHBoxLayout;
  auto* export_button = new QPushButton(export_label);
  auto* close_button = new QPushButton(QObject::tr("Close"));
  buttons->addWidget(export_button);
  buttons->addStretch(1);
  buttons->addWidget(close_button);
  layout->addLayout(buttons);
  QDialog* dialog = w.dialog;
  QObject::connect(close_button, &QPushButton::clicked, dialog, &QDialog::close);
  QObject::connect(export_button, &QPushButton::clicked, dialog, [dialog, title, file_name, filter, text] {
    const QString path = QFileDialog::getSaveFileName(dialog, title, file_name, filter);
    if (path.isEmpty()) return;
    QFile f(path);
    const std::string content = text();
    if (!f.open(QIODevice::WriteOnly) || f.write(content.data(), static_cast<qint64>(content.size())) < 0)
      QMessageBox::warning(dialog, title, QObject::tr("Cannot write %1").arg(path));
  });
  return w;
}

QDialog* show_table_window(const TableWindow& w) {
  w.table->setSortingEnabled(true);
  w.table->sortByColumn(0, Qt::AscendingOrder);
  for (int c = 0; c < w.table->columnCount(); ++c) w.table->resizeColumnToContents(c);
  w.dialog->resize(1150, 420);
  w.dialog->show();
  return w.dialog;
}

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
  objects_->setColumnCount(8);
  objects_->setRootIsDecorated(false);
  objects_->setSelectionMode(QAbstractItemView::ExtendedSelection);
  objects_->setSortingEnabled(true);
  objects_->sortByColumn(0, Qt::AscendingOrder);
  objects_->setHeaderLabels({tr("Object"), tr("Contours"), tr("Sections"), tr("Lines"), tr("Area"), tr("Volume"),
                             tr("Genus"), tr("Surface")});
  objects_->header()->setStretchLastSection(false);
  objects_->header()->setSectionResizeMode(0, QHeaderView::Stretch);
  for (int c = 1; c < 8; ++c) objects_->header()->setSectionResizeMode(c, QHeaderView::ResizeToContents);
  objects_->header()->setMinimumSectionSize(40);
  list_panel->setMinimumWidth(440);
  list_layout->addWidget(filter_);
  list_layout->addWidget(objects_);
  auto* dock = new QDockWidget(tr("Objects"), this);
  dock->setObjectName("objects");
  dock->setWidget(list_panel);
  addDockWidget(Qt::LeftDockWidgetArea, dock);

  // Measurements of the selected objects' surfaces: copy and CSV export.
  auto* measure_panel = new QWidget;
  auto* measure_layout = new QVBoxLayout(measure_panel);
  measure_layout->setContentsMargins(2, 2, 2, 2);
  measurements_ = new QTreeWidget;
  measurements_->setRootIsDecorated(false);
  measurements_->setColumnCount(6);
  measurements_->setHeaderLabels({tr("Object"), tr("Area"), tr("Volume"), tr("Genus"), tr("Triangles"), tr("Surface")});
  measurements_->header()->setSectionResizeMode(0, QHeaderView::Stretch);
  auto* buttons = new QHBoxLayout;
  auto* copy_button = new QPushButton(tr("Copy"));
  auto* csv_button = new QPushButton(tr("Export CSV..."));
  buttons->addWidget(copy_button);
  buttons->addWidget(csv_button);
  buttons->addStretch(1);
  patch_radius_ = new QDoubleSpinBox;
  patch_radius_->setRange(0, 1e6);
  patch_radius_->setDecimals(4);
  patch_radius_->setSingleStep(0.1);
  patch_radius_->setSpecialValueText(tr("off"));
  patch_radius_->setToolTip(tr("With a radius, a click on a surface measures the patch of it within that distance of the "
                               "click, along the surface (series units): its area and the volume it closes"));
  buttons->addWidget(new QLabel(tr("Patch radius")));
  buttons->addWidget(patch_radius_);
  connect(patch_radius_, qOverload<double>(&QDoubleSpinBox::valueChanged), this, [this](double r) {
    if (r > 0) return;
    picked_patch_.reset();
    view3d_->set_patch(nullptr, {});
    refresh_measurements();
  });
  measure_layout->addWidget(measurements_);
  measure_layout->addLayout(buttons);
  auto* measure_dock = new QDockWidget(tr("Measurements"), this);
  measure_dock->setObjectName("measurements");
  measure_dock->setWidget(measure_panel);
  addDockWidget(Qt::LeftDockWidgetArea, measure_dock);
  connect(copy_button, &QPushButton::clicked, this, [this] {
    QApplication::clipboard()->setText(QString::fromStdString(measurements_table('\t')));
    say(tr("Measurements copied (tab-separated)"));
  });
  connect(csv_button, &QPushButton::clicked, this, [this] {
    const QString path = QFileDialog::getSaveFileName(this, tr("Export measurements"), "measurements.csv",
                                                      tr("CSV (*.csv)"));
    if (path.isEmpty()) return;
    QFile f(path);
    if (!f.open(QIODevice::WriteOnly | QIODevice::Truncate)) {
      QMessageBox::warning(this, tr("Cannot write"), tr("Cannot write %1: %2").arg(path, f.errorString()));
      return;
    }
    f.write(QByteArray::fromStdString(measurements_table(',')));
    say(tr("Measurements written to %1").arg(path));
  });

  info_ = new QPlainTextEdit;
  info_->setReadOnly(true);
  info_->setFont(QFontDatabase::systemFont(QFontDatabase::FixedFont));
  auto* info_dock = new QDockWidget(tr("Series"), this);
  info_dock->setObjectName("series");
  info_dock->setWidget(info_);
  addDockWidget(Qt::LeftDockWidgetArea, info_dock);

  // The generalized Voronoi diagram: the selected object's neighbourhood and an exploded view.
  auto* gvd_panel = new QWidget;
  auto* gvd_layout = new QVBoxLayout(gvd_panel);
  gvd_layout->setContentsMargins(2, 2, 2, 2);
  gvd_summary_ = new QLabel(tr("No diagram yet: Surfaces > Generalized Voronoi diagram"));
  gvd_summary_->setWordWrap(true);
  auto* gvd_row = new QHBoxLayout;
  gvd_rings_ = new QSpinBox;
  gvd_rings_->setRange(-1, 50);
  gvd_rings_->setValue(-1);
  gvd_rings_->setSpecialValueText(tr("all"));
  gvd_rings_->setToolTip(tr("Show the selected object and its neighbours up to this many cells away (the GVD's dual graph)"));
  gvd_explode_ = new QSlider(Qt::Horizontal);
  gvd_explode_->setRange(0, 100);
  gvd_explode_->setToolTip(tr("Move the objects away from the selected one along the GVD's normals, ring by ring"));
  gvd_row->addWidget(new QLabel(tr("Rings")));
  gvd_row->addWidget(gvd_rings_);
  gvd_row->addWidget(new QLabel(tr("Explode")));
  gvd_row->addWidget(gvd_explode_, 1);
  auto* path_row = new QHBoxLayout;
  gvd_from_ = new QLineEdit;
  gvd_to_ = new QLineEdit;
  gvd_from_->setPlaceholderText(tr("from X,Y,Z"));
  gvd_to_->setPlaceholderText(tr("to X,Y,Z"));
  auto* path_button = new QPushButton(tr("Path"));
  path_button->setToolTip(tr("The shortest path along the diagram between the two points: on the bisectors, away from the objects"));
  gvd_pick_ = new QPushButton(tr("Pick"));
  gvd_pick_->setCheckable(true);
  gvd_pick_->setToolTip(tr("Click the path's two ends on the surfaces in the 3-D view; the path follows"));
  path_row->addWidget(gvd_from_, 1);
  path_row->addWidget(gvd_to_, 1);
  path_row->addWidget(gvd_pick_);
  path_row->addWidget(path_button);
  connect(gvd_pick_, &QPushButton::toggled, this, [this](bool on) {
    gvd_picked_from_ = false;
    view3d_->set_point_picking(on);
    if (on) say(tr("Click the path's start on a surface in the 3-D view"));
  });
  aligned_shown_ = new QCheckBox(tr("Aligned cells"));
  aligned_shown_->setChecked(true);
  aligned_shown_->setEnabled(false);
  aligned_shown_->setToolTip(tr("Show the aligned cells (Surfaces > Aligned cells), shrunk, in their objects' colours"));
  gvd_layout->addWidget(gvd_summary_);
  gvd_layout->addLayout(gvd_row);
  gvd_layout->addLayout(path_row);
  gvd_layout->addWidget(aligned_shown_);
  connect(path_button, &QPushButton::clicked, this, [this] {
    auto parse = [](const QString& text, Vec3& p) {
      const QStringList parts = text.split(',');
      if (parts.size() != 3) return false;
      bool a = false, b = false, c = false;
      p = {parts[0].trimmed().toDouble(&a), parts[1].trimmed().toDouble(&b), parts[2].trimmed().toDouble(&c)};
      return a && b && c;
    };
    Vec3 from, to;
    if (!parse(gvd_from_->text(), from) || !parse(gvd_to_->text(), to)) {
      QMessageBox::information(this, tr("Path on the diagram"), tr("Give both points as X,Y,Z (series units)."));
      return;
    }
    find_gvd_path(from, to);
  });
  auto* gvd_dock = new QDockWidget(tr("Voronoi cells"), this);
  gvd_dock->setObjectName("gvd");
  gvd_dock->setWidget(gvd_panel);
  addDockWidget(Qt::LeftDockWidgetArea, gvd_dock);
  volume_panel_ = new VolumePanel;
  auto* volume_dock = new QDockWidget(tr("Volume"), this);
  volume_dock->setObjectName("volume");
  volume_dock->setWidget(volume_panel_);
  addDockWidget(Qt::RightDockWidgetArea, volume_dock);
  volume_dock_ = volume_dock;
  iso_timer_ = new QTimer(this);
  iso_timer_->setSingleShot(true);
  iso_timer_->setInterval(40);
  connect(iso_timer_, &QTimer::timeout, this, [this] { refresh_isosurface(); });
  connect(volume_panel_, &VolumePanel::isovalue_changed, this, [this] { iso_timer_->start(); });
  connect(volume_panel_, &VolumePanel::isosurface_toggled, this, [this] { refresh_isosurface(); });
  connect(volume_panel_, &VolumePanel::rendering_toggled, this, [this](bool on) { set_volume_rendering(on); });
  connect(volume_panel_, &VolumePanel::persistence_changed, this, [this](double f) { set_tree_persistence(f); });
  connect(volume_panel_->tree_view(), &ContourTreeView::arc_clicked, this, [this](std::uint32_t a) { select_branch(a); });
  connect(volume_panel_, &VolumePanel::transfer_function_changed, this,
          [this] { view3d_->set_transfer_function(volume_panel_->transfer_function()); });
  connect(gvd_rings_, qOverload<int>(&QSpinBox::valueChanged), this, [this] { refresh_gvd_view(); });
  connect(aligned_shown_, &QCheckBox::toggled, this, [this] { refresh_aligned_view(); });
  connect(gvd_explode_, &QSlider::valueChanged, this, [this] { refresh_gvd_view(); });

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
  // The log: every status message, warning and error of the session, with its time.
  log_ = new QPlainTextEdit;
  log_->setReadOnly(true);
  log_->setMaximumBlockCount(20000);
  log_->setFont(QFontDatabase::systemFont(QFontDatabase::FixedFont));
  log_dock_ = new QDockWidget(tr("Log"), this);
  log_dock_->setObjectName("log");
  log_dock_->setWidget(log_);
  addDockWidget(Qt::RightDockWidgetArea, log_dock_);
  if (volume_dock_) {
    tabifyDockWidget(volume_dock_, log_dock_);
    volume_dock_->raise();
  }

  connect(filter_, &QLineEdit::textChanged, this, [this] { refresh_object_list(); });
  connect(objects_, &QTreeWidget::itemSelectionChanged, this, [this] {
    const auto items = objects_->selectedItems();
    section_view_->set_selected_object(items.isEmpty() ? std::string() : items.front()->text(0).toStdString());
    picked_section_ = {0, -1};
    refresh_measurements();
    if (gvd_ && (gvd_rings_->value() >= 0 || gvd_explode_->value() > 0)) refresh_gvd_view();
    if (aligned_) refresh_aligned_view();
  });
  connect(view3d_, &View3D::surface_clicked, this, &MainWindow::pick_surface);
  connect(view3d_, &View3D::point_picked, this, &MainWindow::gvd_point_picked);
  connect(section_view_, &SectionView::contour_clicked, this, [this](int section, int contour) {
    picked_contour_ = {section, contour};
    refresh_measurements();
  });
  connect(view3d_, &View3D::surface_point_clicked, this, [this](const QString& name, long triangle, Vec3 at) {
    if (patch_radius_->value() > 0 && triangle >= 0)
      grow_patch(name, static_cast<std::uint32_t>(triangle), at, patch_radius_->value());
  });
  connect(section_view_, &SectionView::image_problem, this, [this](const QString& path, const QString& why) {
    const QString text = tr("Cannot show the section image %1: %2 (the traces are shown without it)").arg(path, why);
    std::fprintf(stderr, "%s\n", qPrintable(text));
    say(text);
  });
  connect(section_view_, &SectionView::object_clicked, this, [this](const QString& name) {
    select_object(name);
    say(tr("Selected %1").arg(name));
  });
  connect(view3d_, &View3D::contour_clicked, this, [this](int section, const QString& name) {
    go_to_section(section);
    section_view_->set_selected_object(name.toStdString());
    say(tr("Picked %1 on section %2").arg(name).arg(doc_.series().sections[section].index));
  });

  doc_.add_listener([this](std::uint32_t mask) { on_document_changed(mask); });
  build_menus();
  autosave_timer_ = new QTimer(this);
  connect(autosave_timer_, &QTimer::timeout, this, [this] { autosave(); });
  set_autosave_interval(120);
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
  file->addAction(tr("&Save project"), this, [this] { save_project({}); }, QKeySequence::Save);
  file->addAction(tr("Save project &as..."), this, [this] {
    const QString name = QString::fromStdString(doc_.series().name.empty() ? "project" : doc_.series().name);
    const QString path = QFileDialog::getSaveFileName(this, tr("Save project"), name + kProjectExtension,
                                                      tr("Ultramesh projects (*.umproj)"));
    if (!path.isEmpty()) save_project(path);
  }, QKeySequence::SaveAs);
  file->addAction(tr("Re&cover autosaved work..."), this, [this] {
    if (stale_autosaves().isEmpty()) {
      QMessageBox::information(this, tr("Recover autosaved work"), tr("No autosaved work is waiting: every Ultramesh that "
                                                                      "autosaved closed cleanly or is still running."));
      return;
    }
    offer_recovery();
  });
  file->addSeparator();
  file->addAction(tr("&Export surfaces..."), this, [this] { ask_and_export(); },
                  QKeySequence(Qt::CTRL | Qt::Key_E));
  file->addSeparator();
  file->addAction(tr("Export ca&ble models (NEURON hoc, SWC)..."), this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Folder to write the cable models into"));
    if (!dir.isEmpty()) export_cables(dir);
  });
  file->addAction(tr("Export section &Voronoi diagram..."), this, [this] {
    if (!section_gvd_) {
      QMessageBox::information(this, tr("Export section Voronoi diagram"),
                               tr("No diagram yet: use Contours > Voronoi diagram of this section first."));
      return;
    }
    const QString path = QFileDialog::getSaveFileName(
        this, tr("Export section Voronoi diagram"), "section_gvd.obj",
        tr("OBJ, a group per cell (*.obj);;PLY, the two cells per segment (*.ply);;VTK (*.vtk)"));
    if (!path.isEmpty()) export_section_gvd(path);
  });
  file->addAction(tr("Export &generalized Voronoi diagram..."), this, [this] {
    if (!gvd_) {
      QMessageBox::information(this, tr("Export generalized Voronoi diagram"),
                               tr("No diagram yet: use Surfaces > Generalized Voronoi diagram first."));
      return;
    }
    const QString path = QFileDialog::getSaveFileName(
        this, tr("Export generalized Voronoi diagram"), "gvd.obj",
        tr("OBJ, a group per cell (*.obj);;PLY, the two cells per facet (*.ply);;VTK (*.vtk)"));
    if (!path.isEmpty()) export_gvd(path);
  });
  file->addAction(tr("Export a&ligned cells..."), this, [this] {
    if (!aligned_) {
      QMessageBox::information(this, tr("Export aligned cells"), tr("No aligned cells yet: use Surfaces > Aligned cells first."));
      return;
    }
    const QString path = QFileDialog::getSaveFileName(this, tr("Export aligned cells"), "cells.vtu",
                                                      tr("VTK polyhedra (*.vtu);;OBJ, a group per cell (*.obj)"));
    if (!path.isEmpty()) export_aligned_cells(path);
  });
  file->addAction(tr("Export extracellular &space..."), this, [this] {
    if (!ecs_) {
      QMessageBox::information(this, tr("Export extracellular space"),
                               tr("No extracellular space yet: use Surfaces > Extracellular space first."));
      return;
    }
    const QString path = QFileDialog::getSaveFileName(this, tr("Export extracellular space"), "ecs.obj",
                                                      tr("OBJ (the space and the clipped objects) (*.obj)"));
    if (!path.isEmpty()) export_extracellular_space(path);
  });
  QAction* quit = file->addAction(tr("&Quit"), qApp, &QApplication::closeAllWindows);
  quit->setShortcut(QKeySequence::Quit);

  QMenu* edit = menuBar()->addMenu(tr("&Edit"));
  undo_ = edit->addAction(tr("&Undo"), this, [this] { undo(); });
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

  QMenu* contours = menuBar()->addMenu(tr("&Contours"));
  // δ for the operations that keep objects apart; 0 when the user cancels.
  auto ask_delta = [this](const QString& title, const QString& what) {
    bool ok = false;
    const double delta = QInputDialog::getDouble(this, title, what, 0.01, 1e-6, 100.0, 4, &ok);
    return ok ? delta : 0.0;
  };
  contours->addAction(tr("&Curate (keep objects apart)..."), this, [this, ask_delta] {
    const double delta = ask_delta(tr("Curate contours"),
                                   tr("On every section, contours of different objects end at least this far apart\n"
                                      "(series units; an object mostly inside another keeps its trace):"));
    if (delta > 0) curate_contours(delta);
  });

  contours->addAction(tr("&Voronoi diagram of this section..."), this, [this] {
    bool ok = false;
    const int depth = QInputDialog::getInt(
        this, tr("Voronoi diagram of this section"),
        tr("Deepest quadtree level (the finest cells are 2^-depth of the contours' extent;\n"
           "contours closer than that cannot be separated):"),
        section_gvd_depth_, 1, 30, 1, &ok);
    if (ok) compute_section_gvd(depth);
  });

  QMenu* surfaces = menuBar()->addMenu(tr("&Surfaces"));
  surfaces->addAction(tr("&Reconstruct all objects"), this, [this] { reconstruct_surfaces(); },
                      QKeySequence(Qt::CTRL | Qt::Key_R));
  surfaces->addAction(tr("Reconstruct as a &forest (objects kept apart)..."), this, [this, ask_delta] {
    const double delta = ask_delta(tr("Reconstruct as a forest"),
                                   tr("Curate the contours, tile every object, move objects apart along z and certify "
                                      "them\ntogether: no intersections, and at least this gap between objects (series units):"));
    if (delta > 0) reconstruct_forest(delta);
  });
  surfaces->addAction(tr("Reconstruct as a forest in &blocks (bounded memory)..."), this, [this, ask_delta] {
    const double delta = ask_delta(tr("Reconstruct as a forest in blocks"),
                                   tr("As Reconstruct as a forest, a block of sections at a time (the same surfaces,\n"
                                      "in memory that does not grow with the series). Gap between objects (series units):"));
    if (!(delta > 0)) return;
    bool ok = false;
    const int slabs = QInputDialog::getInt(this, tr("Reconstruct as a forest in blocks"),
                                           tr("Slabs (gaps between sections) per block:"), 16, 1, 100000, 1, &ok);
    if (ok) reconstruct_forest(delta, {}, slabs);
  });

  surfaces->addSeparator();
  surfaces->addAction(tr("R&epair surfaces"), this, [this] { repair_surfaces(); });
  surfaces->addAction(tr("&Improve surfaces (decimate, keep objects apart)..."), this, [this] {
    bool ok = false;
    const double keep = QInputDialog::getDouble(this, tr("Improve surfaces"),
                                                tr("Fraction of the triangles to keep (1: no decimation):"), 0.2, 0.01, 1.0,
                                                2, &ok);
    if (!ok) return;
    const double delta = QInputDialog::getDouble(
        this, tr("Improve surfaces"),
        tr("Keep every pair of objects at least this far apart (series units; 0: not watched):"), 0.01, 0, 1e6, 4, &ok);
    if (ok) improve_surfaces(delta > 0 ? delta : -1, keep);
  });
  surfaces->addAction(tr("Re&mesh (CVT)..."), this, [this] { ask_and_remesh(); });
  surfaces->addAction(tr("Remesh re&port..."), this, [this] { show_remesh_report(); });
  surfaces->addAction(tr("Mesh &quality..."), this, [this] { show_quality(); });
  surfaces->addSeparator();
  surfaces->addAction(tr("E&xtracellular space..."), this, [this] {
    const auto set = surfaces_or_say(doc_.state(), tr("Extracellular space"));
    if (!set) return;
    const EcsBox suggested = ecs_box_ ? *ecs_box_ : ops::box_around(*set->meshes, 0.02);
    bool ok = false;
    const QString text = QInputDialog::getText(
        this, tr("Extracellular space"),
        tr("The box X0,Y0,Z0,X1,Y1,Z1 (series units). Its space minus the objects becomes one closed\n"
           "surface with a region per box face and per object wall; objects are cut at the box:"),
        QLineEdit::Normal, QString::fromStdString(ops::ecs_box_text(suggested)), &ok);
    if (!ok) return;
    try {
      build_extracellular_space(ops::parse_ecs_box(text.toStdString()));
    } catch (const Error& e) {
      QMessageBox::warning(this, tr("Extracellular space"), QString::fromStdString(e.what()));
    }
  });
  surfaces->addAction(tr("&Tetrahedral mesh (TetGen)..."), this, [this] { ask_and_tetrahedralize(); });
  surfaces->addAction(tr("&Generalized Voronoi diagram..."), this, [this] {
    if (!surfaces_or_say(doc_.state(), tr("Generalized Voronoi diagram"))) return;
    bool ok = false;
    const int depth = QInputDialog::getInt(
        this, tr("Generalized Voronoi diagram"),
        tr("Deepest octree level (the finest cells are 2^-depth of the objects' extent;\n"
           "objects closer than that cannot be separated):"),
        gvd_depth_, 1, 30, 1, &ok);
    if (ok) compute_gvd(depth);
  });
  surfaces->addAction(tr("&Aligned cells (Voronoi cells of the diagram, cut by it)"), this,
                      [this] { compute_aligned_cells(); });
  surfaces->addSeparator();
  surfaces->addAction(tr("Reduce to &cable models (NEURON)"), this, [this] { reduce_to_cables(); });
  QMenu* volume = menuBar()->addMenu(tr("Vol&ume"));
  volume->addAction(tr("&Signed distance of the surfaces..."), this, [this] {
    const auto set = surfaces_or_say(doc_.state(), tr("Signed distance volume"));
    if (!set) return;
    Box3 b;
    for (const auto& m : *set->meshes)
      for (const Vec3& p : m.mesh.positions()) b.extend(p);
    const double longest = std::max({b.hi.x - b.lo.x, b.hi.y - b.lo.y, b.hi.z - b.lo.z});
    bool ok = false;
    const double spacing = QInputDialog::getDouble(
        this, tr("Signed distance volume"),
        tr("Sample spacing (series units; %1 gives about 128 samples along the longest side):").arg(longest / 128, 0, 'g', 4),
        longest / 128, longest / 4096, longest, 6, &ok);
    if (ok) compute_sdf(spacing);
  });
  volume->addAction(tr("&Open volume (HDF5, NRRD, TIFF stack)..."), this, [this] {
    const QString path = QFileDialog::getOpenFileName(this, tr("Open volume"), QString(), tr("Volumes (*.h5 *.hdf5 *.hdf *.nrrd *.nhdr *.tif *.tiff)"));
    if (!path.isEmpty()) open_volume(path);
  });
  volume->addAction(tr("Open image stac&k (a folder of PNG or TIFF slices)..."), this, [this] {
    const QString dir = QFileDialog::getExistingDirectory(this, tr("Open image stack"));
    if (dir.isEmpty()) return;
    bool ok = false;
    const QString text = QInputDialog::getText(this, tr("Open image stack"),
                                               tr("Voxel size X Y Z in microns (the images do not state it):"),
                                               QLineEdit::Normal, "0.004 0.004 0.04", &ok);
    if (!ok) return;
    const QStringList parts = text.split(' ', Qt::SkipEmptyParts);
    std::array<double, 3> voxel{1, 1, 1};
    bool good = parts.size() == 3;
    for (int i = 0; good && i < 3; ++i) voxel[static_cast<std::size_t>(i)] = parts[i].toDouble(&good);
    if (!good || voxel[0] <= 0 || voxel[1] <= 0 || voxel[2] <= 0)
      return stop_with(tr("Open image stack"), tr("Give three positive numbers, e.g. 0.004 0.004 0.04."));
    open_volume(dir, {}, voxel);
  });
  volume->addAction(tr("Sa&ve volume as HDF5..."), this, [this] {
    if (!volume_) return stop_with_notice(tr("Save volume"), tr("No volume yet."));
    const QString path = QFileDialog::getSaveFileName(this, tr("Save volume"), QString(), tr("HDF5 volume (*.h5)"));
    if (!path.isEmpty()) save_volume(path);
  });
  volume->addAction(tr("Save &isosurface..."), this, [this] {
    if (!isosurface_) return stop_with_notice(tr("Save isosurface"), tr("No isosurface yet."));
    const QString path = QFileDialog::getSaveFileName(this, tr("Save isosurface"), QString(), tr("Meshes (*.obj *.off *.ply *.stl)"));
    if (!path.isEmpty()) save_isosurface(path);
  });
  QMenu* view = menuBar()->addMenu(tr("&View"));
  view->addAction(tr("&Fit section"), this, [this] { section_view_->fit_all(); }, QKeySequence(Qt::Key_F));
  view->addAction(tr("&Reset 3-D camera"), this, [this] { view3d_->reset_camera(); }, QKeySequence(Qt::Key_R));
  view->addAction(log_dock_->toggleViewAction());
  images_action_ = view->addAction(tr("Section &images"), this, [this](bool on) { section_view_->set_images_shown(on); });
  images_action_->setCheckable(true);
  images_action_->setChecked(true);
  images_action_->setShortcut(QKeySequence(Qt::Key_I));
  images_action_->setToolTip(tr("The sections' EM images under the traces, placed by their transforms"));

  QMenu* help = menuBar()->addMenu(tr("&Help"));
  help->addAction(tr("&About Ultramesh"), this, [this] {
    QMessageBox::about(this, tr("About Ultramesh"),
                       tr("<b>Ultramesh 0.1</b><p>Analysis-ready models from serial-section tracings "
                          "(after J. M. Edwards, VolRoverN, 2013).</p><p>GPL-3.0-or-later.</p>"));
  });
}

void MainWindow::open_path(const QString& path, std::function<void()> then) {
  auto result = std::make_shared<Series>();
  auto surfaces = std::make_shared<std::vector<Object>>();
  const std::string p = path.toStdString();
  const QString suffix = QFileInfo(path).suffix().toLower();
  const bool mesh_file = suffix == "obj" || suffix == "off" || suffix == "ply" || suffix == "stl";
  if (suffix == "umproj" || is_project_file(p)) return open_project(path, path, then);
  tasks_->run(tr("Opening %1").arg(QFileInfo(path).fileName()),
              [result, surfaces, p, mesh_file](Progress& progress) {
                if (!mesh_file) {
                  *result = read_any(p, progress);
                  return;
                }
                // Surface meshes made elsewhere: objects without contours, certified as read
                // (Surfaces > Repair surfaces fixes what fails), to remesh, improve, measure.
                std::vector<NamedMesh> meshes = read_meshes(p);
                result->name = std::filesystem::path(p).stem().string();
                result->source_path = p;
                result->format = "surface mesh";
                result->units = "mesh units";  // a mesh file states none
                progress.set_total_weight(static_cast<double>(meshes.size()));
                for (std::size_t k = 0; k < meshes.size(); ++k) {
                  progress.begin_stage("certifying " + meshes[k].name, 1);
                  Object o;
                  o.name = meshes[k].name;
                  o.color = Color::from_hsv(0.618034 * static_cast<double>(k) + 0.08, 0.55, 0.9);
                  Progress inner;
                  inner.follow_cancellation_of(&progress);
                  const MeshCertificate c = certify_mesh(meshes[k].mesh, inner);
                  o.mesh = std::make_shared<const SurfaceMesh>(std::move(meshes[k].mesh));
                  o.figures = changed_surface_figures(*o.mesh, c, -1);
                  surfaces->push_back(std::move(o));
                }
              },
              [this, result, surfaces, path, then, mesh_file](const QString& error) {
                if (ended_without_result(error, tr("Opening cancelled; nothing changed"), tr("Cannot open"))) return;
                doc_.reset(std::move(*result), std::move(*surfaces));
                last_remesh_ = nullptr;
                project_path_.clear();
                saved_state_ = doc_.snapshot();  // as opened: nothing to save yet
                add_recent(path);
                refresh_title();
                const Series& s = doc_.series();
                if (mesh_file) {
                  std::size_t certified = 0;
                  for (const auto& [id, o] : doc_.state().objects) certified += o->figures.certified ? 1 : 0;
                  say(tr("Opened %1: %2 surfaces, %3 certified (Surfaces > Repair surfaces fixes the others)")
                                       .arg(path).arg(doc_.state().objects.size()).arg(certified));
                } else {
                  say(tr("Opened %1: %2 sections, %3 skipped items (see Series panel)")
                                       .arg(path).arg(s.sections.size()).arg(s.skipped.size()));
                }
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
                if (ended_without_result(error, tr("Reconstruction cancelled; nothing changed"), tr("Reconstruction failed"))) return;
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
                  copy->cable = nullptr;  // made from the old mesh
                  copy->triangle_group = nullptr;
                  copy->figures = figures_of(r);
                  (r.certified() ? certified : failed)++;
                  obj = copy;
                }
                doc_.commit(std::move(next), kChangeMeshes, "reconstruct surfaces");
                say(tr("Reconstructed %1 objects: %2 certified, %3 not certified (Edit > Undo removes them)")
                                     .arg(result->objects.size()).arg(certified).arg(failed));
                if (then) then();
              });
}

void MainWindow::curate_contours(double delta, std::function<void()> then) {
  auto snapshot = doc_.snapshot();
  auto result = std::make_shared<CurationResult>();
  tasks_->run(tr("Curating contours"),
              [snapshot, result, delta](Progress& progress) {
                CurationOptions o;
                o.delta = delta;
                *result = curate(*snapshot->series, o, progress);
              },
              [this, result, delta, then](const QString& error) {
                if (ended_without_result(error, tr("Curation cancelled; nothing changed"), tr("Curation failed"))) return;
                DocumentState next = state_after_curation(*result);
                doc_.commit(std::move(next), kChangeAll, "curate contours");
                const std::string summary = ops::curation_summary(*result, delta);
                std::fprintf(stderr, "%s\n", summary.c_str());
                say(QString::fromStdString(summary) + tr(" (Edit > Undo restores the contours)"));
                if (then) then();
              });
}

void MainWindow::ask_and_export() {
  std::size_t with_mesh = 0;
  for (const auto& [id, o] : doc_.state().objects)
    if (o->mesh) ++with_mesh;
  if (with_mesh == 0) {
    stop_with_notice(tr("Export surfaces"), tr("No object has a surface yet: use Surfaces > Reconstruct first."));
    return;
  }
  const double scale = microns_per_unit(doc_.series().units);
  QDialog dialog(this);
  dialog.setWindowTitle(tr("Export surfaces"));
  auto* form = new QFormLayout(&dialog);
  auto* format = new QComboBox(&dialog);
  format->addItem(tr("MCell model (MDL) with contact regions"), "mdl");
  format->addItem(tr("OBJ, one file per object"), "obj");
  format->addItem(tr("OBJ, all objects in one file"), "obj1");
  format->addItem(tr("OFF, one file per object"), "off");
  format->addItem(tr("PLY (binary), one file per object"), "ply");
  format->addItem(tr("STL (binary), one file per object"), "stl");
  form->addRow(tr("Format:"), format);
  auto* contact = new QDoubleSpinBox(&dialog);
  contact->setDecimals(4);
  contact->setRange(0, 100);
  contact->setSingleStep(0.005);
  contact->setValue(scale > 0 ? 0.03 / scale : 0.03);
  contact->setSuffix(" " + QString::fromStdString(doc_.series().units));
  contact->setToolTip(tr("Triangles of each object within this distance of another become a region contact_A_B on both (0: none)"));
  form->addRow(tr("Contact distance:"), contact);
  QObject::connect(format, QOverload<int>::of(&QComboBox::currentIndexChanged), contact,
                   [format, contact] { contact->setEnabled(format->currentData().toString() == "mdl"); });
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, &dialog);
  form->addRow(buttons);
  QObject::connect(buttons, &QDialogButtonBox::accepted, &dialog, &QDialog::accept);
  QObject::connect(buttons, &QDialogButtonBox::rejected, &dialog, &QDialog::reject);
  if (dialog.exec() != QDialog::Accepted) return;
  const QString dir = QFileDialog::getExistingDirectory(this, tr("Folder to export %1 surfaces into").arg(with_mesh));
  if (dir.isEmpty()) return;
  export_surfaces(dir, format->currentData().toString(), contact->value());
}

void MainWindow::export_surfaces(const QString& dir, const QString& format, double contact_distance,
                                 std::function<void()> then) {
  const auto surfaces = surfaces_or_say(doc_.state(), tr("Export surfaces"));
  if (!surfaces) return;
  auto meshes = surfaces->meshes;
  ops::ExportOptions eo;
  if (format == "mdl") {
    try {
      eo = ops::mdl_export_options(doc_.series().units, contact_distance, 0,
                                   "the Ultramesh app from " + doc_.series().name);
    } catch (const Error& e) {
      stop_with(tr("Export surfaces"), QString::fromStdString(e.what()));
      return;
    }
  } else {
    eo.format = format == "obj1" ? "obj" : format.toStdString();
    eo.single_file = format == "obj1";
  }
  const std::string base = doc_.series().name.empty() ? "surfaces" : doc_.series().name;
  auto result = std::make_shared<ops::ExportResult>();
  const std::string out = dir.toStdString();
  tasks_->run(tr("Exporting %1 surfaces").arg(meshes->size()),
              [meshes, result, eo, out, base](Progress& progress) { *result = ops::export_meshes(*meshes, out, base, eo, progress); },
              [this, result, meshes, dir, eo, then](const QString& error) {
                if (ended_without_result(error, tr("Export cancelled"), tr("Export failed"))) return;
                QString text = tr("Exported %1 surfaces to %2").arg(meshes->size()).arg(dir);
                if (eo.format == "mdl") text += tr(" (MCell model, %1 contact regions)").arg(result->contacts.size());
                if (!result->renamed.empty()) text += tr("; %1 names changed for the format").arg(result->renamed.size());
                for (const std::string& r : result->renamed) std::fprintf(stderr, "note: renamed: %s\n", r.c_str());
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                if (then) then();
              });
}

std::optional<MainWindow::SurfaceSet> MainWindow::surfaces_or_say(const DocumentState& state, const QString& title) {
  SurfaceSet set = surfaces_of(state);
  if (!set.meshes->empty()) return set;
  stop_with_notice(title, tr("No object has a surface yet: use Surfaces > Reconstruct first."));
  return std::nullopt;
}

MainWindow::SurfaceSet MainWindow::surfaces_of(const DocumentState& state) {
  SurfaceSet set;
  for (const auto& [id, o] : state.objects)
    if (o->mesh) set.meshes->push_back({o->name, *o->mesh}), set.ids->push_back(id);
  return set;
}

SurfaceFigures MainWindow::figures_of(const ops::ObjectReport& r) {
  SurfaceFigures f;
  f.measured = true;
  f.area = r.tiled.mesh.area();
  f.volume = r.tiled.mesh.signed_volume();
  f.genus = r.certificate.genus;
  f.components = r.certificate.components;
  f.triangles = r.tiled.mesh.num_triangles();
  f.certified = r.certified();
  f.problem = r.first_problem();
  f.min_angle_deg = r.quality.min_angle_deg;
  f.contour_deviation = r.reproduction.max_deviation;
  return f;
}

DocumentState MainWindow::state_after_curation(const CurationResult& result) const {
  // Objects keep their id, colour and visibility by name; the surfaces of objects whose
  // contours changed no longer match them and are dropped.
  std::set<std::string> changed;
  for (const CurationChange& c : result.changes) changed.insert(c.object);
  std::map<std::string, std::shared_ptr<const Object>> before;
  ObjectId last_id = 0;
  for (const auto& [id, o] : doc_.state().objects) {
    before[o->name] = o;
    last_id = std::max(last_id, id);
  }
  DocumentState next;
  next.series = std::make_shared<const Series>(result.series);
  for (Object& o : collect_objects(*next.series)) {
    const auto it = before.find(o.name);
    if (it != before.end()) {
      o.id = it->second->id;
      o.color = it->second->color;
      o.visible = it->second->visible;
      if (!changed.count(o.name)) {
        o.mesh = it->second->mesh;
        o.figures = it->second->figures;
        o.cable = it->second->cable;
        o.triangle_group = it->second->triangle_group;
      }
    } else {
      o.id = ++last_id;
    }
    const ObjectId id = o.id;
    next.objects[id] = std::make_shared<const Object>(std::move(o));
  }
  return next;
}

void MainWindow::reconstruct_forest(double delta, std::function<void()> then, int block_slabs) {
  auto snapshot = doc_.snapshot();
  struct Outcome {
    ops::ReconstructResult result;
    ops::ReconstructedForest forest;
    std::string blocks;  // what the blocks did, when in blocks
  };
  auto out = std::make_shared<Outcome>();
  // In blocks the separation and certificate hold a block of slabs at a time, their files in a
  // temporary folder removed afterwards: the same surfaces and verdict in less memory.
  std::shared_ptr<QTemporaryDir> folder;
  if (block_slabs > 0) {
    folder = std::make_shared<QTemporaryDir>(QDir::tempPath() + "/ultramesh-blocks-XXXXXX");
    if (!folder->isValid()) {
      stop_with(tr("Reconstruction failed"), tr("cannot create a temporary folder for the blocks in %1").arg(QDir::tempPath()));
      return;
    }
  }
  tasks_->run(block_slabs > 0 ? tr("Reconstructing the forest in blocks of %1 slabs").arg(block_slabs)
                              : tr("Reconstructing the forest"),
              [snapshot, out, delta, block_slabs, folder](Progress& progress) {
                if (block_slabs <= 0) {
                  out->result = ops::reconstruct(*snapshot->series, ops::forest_options(delta), progress);
                  out->forest = ops::certify_reconstructed_forest(out->result, delta, progress);
                  return;
                }
                // Curated here, whole (the document takes the curated contours with all their
                // attributes; the blocks' spool keeps only the rings), then tiled, separated and
                // certified in blocks from the curated series.
                const ops::ReconstructOptions forest = ops::forest_options(delta);
                ops::ReconstructResult curated;
                const Series chosen = ops::select_and_curate(*snapshot->series, forest, curated, progress);
                ops::ReconstructOptions rest = forest;
                rest.curation.reset();
                ops::BlockOptions b;
                b.slabs_per_block = static_cast<std::size_t>(block_slabs);
                b.directory = folder->path().toStdString();
                ops::BlockedReconstruction blocked = ops::reconstruct_in_blocks(chosen, rest, delta, b, progress);
                if (!blocked.boundary_mismatches.empty())
                  throw InvalidInput("", 0, "blocks disagree at a boundary: " + blocked.boundary_mismatches.front(),
                                     "reconstruct with larger blocks, or whole");
                if (!blocked.complete() || !blocked.forest) throw IoError("the blocks were not all computed");
                out->result = std::move(blocked.result);
                out->result.curation = std::move(curated.curation);
                out->result.curate_seconds = curated.curate_seconds;
                out->forest = std::move(*blocked.forest);
                out->blocks = std::to_string(blocked.plan.size()) + " blocks of " + std::to_string(block_slabs) +
                              " slab(s), largest " + std::to_string(blocked.largest_block_triangles) + " triangles";
              },
              [this, out, delta, then, folder](const QString& error) {
                if (ended_without_result(error, tr("Reconstruction cancelled; nothing changed"), tr("Reconstruction failed")))
                  return;
                if (!out->blocks.empty()) {
                  log(tr("Forest reconstructed in %1").arg(QString::fromStdString(out->blocks)));
                  std::fprintf(stderr, "forest reconstructed in %s\n", out->blocks.c_str());
                }
                const auto& objects = out->result.objects;
                // Each object's failing neighbours, by name.
                std::map<std::string, std::vector<std::pair<std::string, double>>> failing;
                const std::vector<std::string>& names = out->forest.names;
                for (const ForestPair& p : out->forest.certificate.failing) {
                  failing[names[p.a]].push_back({names[p.b], p.min_gap});
                  failing[names[p.b]].push_back({names[p.a], p.min_gap});
                }
                DocumentState next = state_after_curation(*out->result.curation);
                std::map<std::string, const ops::ObjectReport*> by_name;
                for (const auto& r : objects) by_name[r.name] = &r;
                for (auto& [id, obj] : next.objects) {
                  auto copy = std::make_shared<Object>(*obj);
                  const auto it = by_name.find(obj->name);
                  if (it == by_name.end()) {  // no contour left after curation
                    copy->mesh = nullptr;
                    copy->cable = nullptr;
                    copy->triangle_group = nullptr;
                    copy->figures = SurfaceFigures{};
                  } else {
                    const ops::ObjectReport& r = *it->second;
                    copy->mesh = r.tiled.failed ? nullptr : std::make_shared<const SurfaceMesh>(r.tiled.mesh);
                    copy->cable = nullptr;
                    copy->triangle_group = nullptr;
                    copy->figures = figures_of(r);
                    copy->figures.forest_checked = true;
                    copy->figures.forest_delta = delta;
                    const auto f = failing.find(obj->name);
                    if (f != failing.end()) copy->figures.forest_failing = f->second;
                  }
                  obj = copy;
                }
                doc_.commit(std::move(next), kChangeAll, "reconstruct forest");
                const std::string summary =
                    ops::forest_summary(out->forest.certificate) + (out->blocks.empty() ? "" : " (from the blocks)");
                std::fprintf(stderr, "%s\n", ops::curation_summary(*out->result.curation, out->result.curation->delta).c_str());
                std::fprintf(stderr, "%s\n", summary.c_str());
                say(QString::fromStdString(summary) + tr(" (Edit > Undo restores the contours)"));
                if (then) then();
              });
}

void MainWindow::say(const QString& text) {
  status_->setText(text);
  log(text);
}

void MainWindow::log(const QString& text) {
  log_->appendPlainText(QTime::currentTime().toString("HH:mm:ss  ") + text);
}

QString MainWindow::log_text() const { return log_->toPlainText(); }

bool MainWindow::save_view3d_png(const QString& path) { return view3d_->save_png(path); }

void MainWindow::click_section(double x, double y) { section_view_->click_at(QPointF(x, y)); }

void MainWindow::stop_with(const QString& title, const QString& text) {
  log(tr("Error: %1: %2").arg(title, text));
  if (scripted_) {
    std::fprintf(stderr, "%s: %s\n", qPrintable(title), qPrintable(text));
    QApplication::exit(1);
    return;
  }
  QMessageBox::warning(this, title, text);
}

void MainWindow::stop_with_notice(const QString& title, const QString& text) {
  if (scripted_) return stop_with(title, text);
  log(tr("%1: %2").arg(title, text));
  QMessageBox::information(this, title, text);
}

void MainWindow::note_problem(const QString& title, const QString& text) {
  log(tr("Warning: %1: %2").arg(title, text));
  if (scripted_) {
    std::fprintf(stderr, "%s: %s\n", qPrintable(title), qPrintable(text));
    return;
  }
  QMessageBox::warning(this, title, text);
}

bool MainWindow::ended_without_result(const QString& error, const QString& when_cancelled,
                                      const QString& failure_title) {
  if (error == "cancelled") {
    say(when_cancelled);
    return true;
  }
  if (!error.isEmpty()) {
    stop_with(failure_title, error);
    return true;
  }
  return false;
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
  refresh_title();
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
    if (s.format == "surface mesh") {
      // Opened from a mesh file: no sections or traces to count; what was read instead.
      std::size_t triangles = 0, certified = 0;
      for (const auto& [id, o] : doc_.state().objects) {
        triangles += o->mesh ? o->mesh->num_triangles() : 0;
        certified += o->figures.certified ? 1 : 0;
      }
      info_->setPlainText(tr("%1 (surface mesh, %2)\n  surfaces     %3\n  triangles    %4\n  certified    %5\n  units        "
                             "as in the file (a mesh file states none)")
                              .arg(QString::fromStdString(s.name), QString::fromStdString(s.source_path))
                              .arg(doc_.state().objects.size()).arg(triangles).arg(certified));
    } else {
      info_->setPlainText(QString::fromStdString(ops::info_text(s, 200)));
    }
    // A mesh file has no sections to show.
    section_view_->setVisible(s.format != "surface mesh");
  }
  if ((mask & (kChangeMeshes | kChangeSeries)) && gvd_) {
    // The diagram was computed from the surfaces before this change.
    gvd_ = nullptr;
    gvd_ids_.clear();
    gvd_summary_->setText(tr("The surfaces changed: compute the diagram again"));
    view3d_->set_gvd(nullptr, {});
    gvd_meshes_ = nullptr;
    aligned_ = nullptr;
    aligned_shown_->setEnabled(false);
    view3d_->set_aligned_cells(nullptr, {}, {}, 0);
    view3d_->set_path({});
  }
  if (mask & kChangeSeries) picked_contour_ = {-1, -1};
  if ((mask & kChangeSeries) && section_gvd_) {
    // The section's diagram was computed from its contours before this change.
    section_gvd_ = nullptr;
    section_view_->set_bisectors(-1, {});
  }
  if ((mask & (kChangeMeshes | kChangeSeries)) && ecs_) {
    // The space was built from the surfaces before this change.
    ecs_ = nullptr;
    view3d_->set_extracellular_space(nullptr, {});
  }
  if (mask & (kChangeMeshes | kChangeObjects | kChangeSeries)) {
    refresh_gvd_view();
    // Surfaces opened from a mesh file have no sections to frame: frame the surfaces.
    if ((mask & kChangeSeries) && doc_.series().sections.empty()) view3d_->reset_camera();
  }
  if (mask & kChangeObjects) {
    const auto hidden = hidden_names();
    section_view_->set_hidden_objects(hidden);
    view3d_->set_hidden_objects(hidden);
  }
  if (mask & (kChangeMeshes | kChangeObjects)) refresh_object_list();
  if (mask & (kChangeMeshes | kChangeObjects | kChangeSeries)) refresh_measurements();
  undo_->setEnabled(doc_.can_undo());
  redo_->setEnabled(doc_.can_redo());
  undo_->setText(doc_.can_undo() ? tr("&Undo %1").arg(QString::fromStdString(doc_.undo_text())) : tr("&Undo"));
  redo_->setText(doc_.can_redo() ? tr("&Redo %1").arg(QString::fromStdString(doc_.redo_text())) : tr("&Redo"));
}

QString MainWindow::state_text(const SurfaceFigures& f) {
  QString state = f.certified ? tr("certified") : tr("not certified");
  if (f.forest_checked)
    state += f.forest_failing.empty() ? tr("; apart")
                                      : tr("; %1 neighbour(s) too close").arg(f.forest_failing.size());
  return state;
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
    if (o->figures.measured) {
      const SurfaceFigures& f = o->figures;
      it->setData(4, Qt::DisplayRole, f.area);
      it->setData(5, Qt::DisplayRole, f.volume);
      it->setData(6, Qt::DisplayRole, f.genus);
      const QString state = state_text(f);
      QString tip = !f.certified           ? QString::fromStdString(f.problem)
                    : f.contour_deviation < 0 ? tr("closed, manifold, outward, no self-intersections (remeshed: the "
                                                   "contours are not reproduced)")
                                              : tr("closed, manifold, outward, no self-intersections, contours reproduced "
                                                   "(largest deviation %1)").arg(f.contour_deviation);
      if (f.forest_checked) {
        if (f.forest_failing.empty()) {
          tip += tr("\nForest: no intersection with another object and at least %1 from each").arg(f.forest_delta);
        } else {
          tip += tr("\nForest (gap %1 required):").arg(f.forest_delta);
          for (const auto& [other, gap] : f.forest_failing)
            tip += gap > 0 ? tr("\n  %1: %2 apart").arg(QString::fromStdString(other)).arg(gap)
                           : tr("\n  %1: intersects").arg(QString::fromStdString(other));
        }
      }
      it->setText(7, state);
      it->setToolTip(7, tip);
      if (!f.certified || !f.forest_failing.empty()) it->setForeground(7, QBrush(QColor(200, 60, 40)));
    }
    QPixmap swatch(12, 12);
    swatch.fill(QColor::fromRgbF(o->color.r, o->color.g, o->color.b));
    it->setIcon(0, QIcon(swatch));
    if (!o->visible) it->setForeground(0, QBrush(Qt::gray));
    objects_->addTopLevelItem(it);
  }
  objects_->setSortingEnabled(true);
}

void MainWindow::select_object(const QString& name) {
  for (int i = 0; i < objects_->topLevelItemCount(); ++i) {
    QTreeWidgetItem* it = objects_->topLevelItem(i);
    if (it->text(0) == name) {
      objects_->setCurrentItem(it);
      objects_->scrollToItem(it);
      return;
    }
  }
}

void MainWindow::refresh_measurements() {
  measurements_->clear();
  double area = 0, volume = 0;
  std::size_t triangles = 0;
  int rows = 0;
  for (QTreeWidgetItem* sel : objects_->selectedItems()) {
    auto found = doc_.state().objects.find(sel->data(0, kIdRole).toULongLong());
    if (found == doc_.state().objects.end() || !found->second->figures.measured) continue;
    const SurfaceFigures& f = found->second->figures;
    auto* it = new QTreeWidgetItem;
    it->setText(0, QString::fromStdString(found->second->name));
    it->setData(1, Qt::DisplayRole, f.area);
    it->setData(2, Qt::DisplayRole, f.volume);
    it->setData(3, Qt::DisplayRole, f.genus);
    it->setData(4, Qt::DisplayRole, static_cast<qulonglong>(f.triangles));
    it->setText(5, state_text(f));
    measurements_->addTopLevelItem(it);
    area += f.area;
    volume += f.volume;
    triangles += f.triangles;
    ++rows;
  }
  // The cable section picked in the 3-D view: its mesh region and its cylinder.
  const auto picked = doc_.state().objects.find(picked_section_.first);
  if (picked != doc_.state().objects.end() && picked->second->cable && picked_section_.second >= 0 &&
      static_cast<std::size_t>(picked_section_.second) < picked->second->cable->sections.size()) {
    const CableSection& cs = picked->second->cable->sections[static_cast<std::size_t>(picked_section_.second)];
    auto* it = new QTreeWidgetItem;
    it->setText(0, tr("%1 cable section %2").arg(QString::fromStdString(picked->second->name)).arg(picked_section_.second));
    it->setData(1, Qt::DisplayRole, cs.area);
    it->setData(2, Qt::DisplayRole, cs.volume);
    it->setData(4, Qt::DisplayRole, static_cast<qulonglong>(cs.triangles));
    it->setText(5, tr("length %1, diameter %2 (cylinder of this area and volume); axis %3")
                       .arg(cs.length, 0, 'g', 4).arg(cs.diameter, 0, 'g', 4).arg(cs.axis_length, 0, 'g', 4));
    measurements_->addTopLevelItem(it);
  }
  // The trace clicked last in the section view: its own area and perimeter.
  const Series& series = doc_.series();
  if (picked_contour_.first >= 0 && static_cast<std::size_t>(picked_contour_.first) < series.sections.size() &&
      picked_contour_.second >= 0 &&
      static_cast<std::size_t>(picked_contour_.second) < series.sections[static_cast<std::size_t>(picked_contour_.first)].contours.size()) {
    const Section& sec = series.sections[static_cast<std::size_t>(picked_contour_.first)];
    const Contour& c = sec.contours[static_cast<std::size_t>(picked_contour_.second)];
    double perimeter = 0;
    auto length = [](Vec2 d) { return std::hypot(d.x, d.y); };
    for (std::size_t i = 0; i + 1 < c.points.size(); ++i) perimeter += length(c.points[i + 1] - c.points[i]);
    if (c.closed && c.points.size() > 2) perimeter += length(c.points.front() - c.points.back());
    auto* it = new QTreeWidgetItem;
    it->setText(0, tr("%1 trace %2 on section %3").arg(QString::fromStdString(c.name)).arg(picked_contour_.second).arg(sec.index));
    if (c.closed) it->setData(1, Qt::DisplayRole, std::abs(c.signed_area()));
    it->setText(5, tr("%1 trace: perimeter %2, %3 points%4")
                       .arg(c.closed ? tr("closed") : tr("open"))
                       .arg(perimeter, 0, 'g', 6)
                       .arg(c.points.size())
                       .arg(c.is_clockwise() ? tr(", clockwise") : QString()));
    measurements_->addTopLevelItem(it);
  }
  // The geodesic patch clicked last, while its surface is the one it was grown on.
  if (picked_patch_) {
    const auto o = doc_.state().objects.find(picked_patch_->id);
    if (o == doc_.state().objects.end() || o->second->mesh != picked_patch_->mesh) {
      picked_patch_.reset();
      view3d_->set_patch(nullptr, {});
    } else {
      const GeodesicPatch& p = picked_patch_->patch;
      auto* it = new QTreeWidgetItem;
      it->setText(0, tr("%1 patch r=%2 at (%3, %4, %5)")
                         .arg(QString::fromStdString(o->second->name))
                         .arg(picked_patch_->radius)
                         .arg(picked_patch_->at.x, 0, 'g', 5)
                         .arg(picked_patch_->at.y, 0, 'g', 5)
                         .arg(picked_patch_->at.z, 0, 'g', 5));
      it->setData(1, Qt::DisplayRole, p.area);
      it->setData(2, Qt::DisplayRole, p.volume);
      it->setData(4, Qt::DisplayRole, static_cast<qulonglong>(p.triangles.size()));
      it->setText(5, p.whole_component ? tr("all of its connected piece of the surface (the radius reaches every point of it)")
                                       : tr("geodesic patch; %1 boundary loop(s), length %2; volume closed by a fan per loop")
                                             .arg(p.boundary_loops)
                                             .arg(p.boundary_length, 0, 'g', 5));
      measurements_->addTopLevelItem(it);
    }
  }
  if (rows > 1) {
    auto* total = new QTreeWidgetItem;
    total->setText(0, tr("Total (%1 objects)").arg(rows));
    total->setData(1, Qt::DisplayRole, area);
    total->setData(2, Qt::DisplayRole, volume);
    total->setData(4, Qt::DisplayRole, static_cast<qulonglong>(triangles));
    QFont bold = total->font(0);
    bold.setBold(true);
    for (int c = 0; c < 6; ++c) total->setFont(c, bold);
    measurements_->addTopLevelItem(total);
  }
}

std::string MainWindow::measurements_table(char sep) const {
  const std::string units = doc_.series().units.empty() ? std::string("units") : doc_.series().units;
  std::string out = "object" + std::string(1, sep) + "area (" + units + "^2)" + sep + "volume (" + units + "^3)" +
                    sep + "genus" + sep + "triangles" + sep + "surface\n";
  for (int i = 0; i < measurements_->topLevelItemCount(); ++i) {
    const QTreeWidgetItem* it = measurements_->topLevelItem(i);
    const std::string name = it->text(0).toStdString();
    out += sep == ',' ? ops::csv_field(name) : name;
    for (int c = 1; c < 6; ++c) {
      out += sep;
      const QVariant v = it->data(c, Qt::DisplayRole);
      out += v.type() == QVariant::Double ? QString::number(v.toDouble(), 'g', 12).toStdString() : v.toString().toStdString();
    }
    out += '\n';
  }
  return out;
}

void MainWindow::go_to_section(int position) {
  const Series& s = doc_.series();
  if (position < 0 || position >= static_cast<int>(s.sections.size())) return;
  if (picked_contour_.first >= 0 && picked_contour_.first != position) {
    picked_contour_ = {-1, -1};  // the view's selection goes with its section
    refresh_measurements();
  }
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

void MainWindow::reduce_to_cables(std::function<void()> then) {
  auto snapshot = doc_.snapshot();
  const auto surfaces = surfaces_or_say(*snapshot, tr("Cable models"));
  if (!surfaces) return;
  const auto meshes = surfaces->meshes;
  const auto ids = surfaces->ids;
  auto result = std::make_shared<ops::CableRunResult>();
  tasks_->run(tr("Reducing %1 surfaces to cable models").arg(meshes->size()),
              [meshes, result](Progress& progress) { *result = ops::reduce_to_cables(*meshes, ops::CableRunOptions{}, progress); },
              [this, snapshot, result, ids, then](const QString& error) {
                if (ended_without_result(error, tr("Cable reduction cancelled; nothing changed"), tr("Cable reduction failed")))
                  return;
                DocumentState next = *snapshot;
                std::size_t reduced = 0, sections = 0;
                QStringList failed;
                for (std::size_t k = 0; k < result->objects.size(); ++k) {
                  const ops::CableObjectResult& r = result->objects[k];
                  auto copy = std::make_shared<Object>(*next.objects.at((*ids)[k]));
                  copy->cable = r.failed ? nullptr : std::make_shared<const CableModel>(r.model);
                  next.objects[(*ids)[k]] = copy;
                  if (r.failed) {
                    failed << QString::fromStdString(r.name + ": " + r.failure);
                    std::fprintf(stderr, "object '%s': not reduced: %s\n", r.name.c_str(), r.failure.c_str());
                  } else {
                    ++reduced, sections += r.model.sections.size();
                  }
                }
                doc_.commit(std::move(next), kChangeMeshes, "reduce to cable models");
                const QString text = tr("%1 cable models, %2 sections; click a surface for its section "
                                        "(Edit > Undo removes them)").arg(reduced).arg(sections);
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                if (!failed.isEmpty())
                  note_problem(tr("Cable models"),
                                       tr("%1 object(s) could not be reduced:\n%2").arg(failed.size()).arg(failed.join("\n")));
                if (then) then();
              });
}

void MainWindow::improve_surfaces(double delta, double keep, std::function<void()> then) {
  auto snapshot = doc_.snapshot();
  const auto surfaces = surfaces_or_say(*snapshot, tr("Improve surfaces"));
  if (!surfaces) return;
  const auto meshes = surfaces->meshes;
  const auto ids = surfaces->ids;
  auto run = std::make_shared<ops::ImproveRun>();
  auto out = std::make_shared<std::vector<NamedMesh>>();
  ImproveOptions options;
  options.delta = delta;
  options.keep_fraction = keep;
  tasks_->run(tr("Improving %1 surfaces").arg(meshes->size()),
              [snapshot, meshes, run, out, options](Progress& progress) {
                *out = ops::improve_run(*meshes, options, snapshot->series.get(), *run, progress);
              },
              [this, snapshot, run, out, ids, delta, then](const QString& error) {
                if (ended_without_result(error, tr("Improvement cancelled; nothing changed"), tr("Improvement failed"))) return;
                DocumentState next = *snapshot;
                std::size_t before = 0, after = 0, certified = 0;
                for (std::size_t k = 0; k < out->size(); ++k) {
                  const ops::ImprovedMesh& r = run->objects[k];
                  auto copy = std::make_shared<Object>(*next.objects.at((*ids)[k]));
                  copy->mesh = std::make_shared<const SurfaceMesh>((*out)[k].mesh);
                  copy->cable = nullptr;  // made from the old mesh
                  copy->triangle_group = nullptr;
                  copy->figures = changed_surface_figures((*out)[k].mesh, r.certificate, r.contour_deviation);
                  if (run->forest_checked) {
                    copy->figures.forest_checked = true;
                    copy->figures.forest_delta = delta;
                    for (const ForestPair& p : run->forest.failing) {
                      if (p.a == k) copy->figures.forest_failing.push_back({run->objects[p.b].name, p.min_gap});
                      if (p.b == k) copy->figures.forest_failing.push_back({run->objects[p.a].name, p.min_gap});
                    }
                  }
                  next.objects[(*ids)[k]] = copy;
                  before += r.stats.triangles_before;
                  after += r.stats.triangles_after;
                  certified += r.certificate.ok() ? 1 : 0;
                }
                doc_.commit(std::move(next), kChangeMeshes, "improve surfaces");
                QString text = tr("Improved %1 surfaces: %2 -> %3 triangles, %4 certified")
                                   .arg(out->size()).arg(before).arg(after).arg(certified);
                if (run->forest_checked)
                  text += run->forest.ok() ? tr("; forest kept %1 apart").arg(delta) : tr("; forest NOT certified");
                text += tr(" (Edit > Undo restores them)");
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                if (then) then();
              });
}

void MainWindow::remesh_surfaces(const RemeshOptions& options, std::function<void()> then) {
  auto snapshot = doc_.snapshot();
  const auto surfaces = surfaces_or_say(*snapshot, tr("Remesh surfaces"));
  if (!surfaces) return;
  const auto meshes = surfaces->meshes;
  const auto ids = surfaces->ids;
  auto run = std::make_shared<ops::RemeshRun>();
  auto out = std::make_shared<std::vector<NamedMesh>>();
  tasks_->run(tr("Remeshing %1 surfaces (%2)").arg(meshes->size()).arg(remesh_method_name(options.method)),
              [meshes, run, out, options](Progress& progress) { *out = ops::remesh_run(*meshes, options, -1, *run, progress); },
              [this, snapshot, run, out, ids, then](const QString& error) {
                if (ended_without_result(error, tr("Remeshing cancelled; nothing changed"), tr("Remeshing failed"))) return;
                DocumentState next = *snapshot;
                std::size_t triangles = 0, certified = 0, errors = 0;
                for (std::size_t k = 0; k < out->size(); ++k) {
                  const ops::RemeshedObject& r = run->objects[k];
                  auto copy = std::make_shared<Object>(*next.objects.at((*ids)[k]));
                  copy->mesh = std::make_shared<const SurfaceMesh>((*out)[k].mesh);
                  copy->cable = nullptr;
                  copy->triangle_group = r.result.output_region.empty()
                                             ? nullptr
                                             : std::make_shared<const std::vector<std::uint32_t>>(r.result.output_region);
                  copy->figures = changed_surface_figures((*out)[k].mesh, r.certificate, -1);
                  next.objects[(*ids)[k]] = copy;
                  triangles += r.result.quality.triangles;
                  certified += r.certificate.ok() ? 1 : 0;
                  errors += r.result.quality.errors;
                }
                doc_.commit(std::move(next), kChangeMeshes, "remesh surfaces");
                last_remesh_ = run;
                const QString text = tr("Remeshed %1 surfaces (%2): %3 triangles, %4 certified, %5 faces with topological "
                                        "errors (Surfaces > Remesh report; Edit > Undo restores them)")
                                         .arg(out->size()).arg(remesh_method_name(run->options.method)).arg(triangles)
                                         .arg(certified).arg(errors);
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                if (then) then();
              });
}

void MainWindow::repair_surfaces(std::function<void()> then) {
  auto snapshot = doc_.snapshot();
  const auto surfaces = surfaces_or_say(*snapshot, tr("Repair surfaces"));
  if (!surfaces) return;
  const auto meshes = surfaces->meshes;
  const auto ids = surfaces->ids;
  auto reports = std::make_shared<std::vector<ops::RepairedObject>>();
  auto out = std::make_shared<std::vector<NamedMesh>>();
  tasks_->run(tr("Repairing %1 surfaces").arg(meshes->size()),
              [meshes, reports, out](Progress& progress) {
                *out = ops::repair_meshes(*meshes, RepairOptions{}, *reports, progress);
              },
              [this, snapshot, reports, out, ids, then](const QString& error) {
                if (ended_without_result(error, tr("Repair cancelled; nothing changed"), tr("Repair failed"))) return;
                DocumentState next = *snapshot;
                std::size_t changed = 0, certified = 0;
                for (std::size_t k = 0; k < out->size(); ++k) {
                  const RepairReport& r = (*reports)[k].report;
                  certified += r.ok() ? 1 : 0;
                  if (r.actions.empty()) continue;
                  auto copy = std::make_shared<Object>(*next.objects.at((*ids)[k]));
                  copy->mesh = std::make_shared<const SurfaceMesh>((*out)[k].mesh);
                  copy->cable = nullptr;
                  copy->triangle_group = nullptr;
                  copy->figures = changed_surface_figures((*out)[k].mesh, r.after, copy->figures.contour_deviation);
                  next.objects[(*ids)[k]] = copy;
                  ++changed;
                }
                if (changed) doc_.commit(std::move(next), kChangeMeshes, "repair surfaces");
                const QString text = tr("Repaired %1 of %2 surfaces; %3 certified").arg(changed).arg(out->size()).arg(certified);
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                if (then) then();
              });
}

void MainWindow::export_cables(const QString& dir, std::function<void()> then) {
  std::vector<NamedMesh> meshes;
  std::vector<std::pair<std::string, std::shared_ptr<const CableModel>>> models;
  for (const auto& [id, o] : doc_.state().objects)
    if (o->mesh && o->cable) {
      meshes.push_back({o->name, *o->mesh});
      models.emplace_back(o->name, o->cable);
    }
  if (models.empty()) {
    stop_with_notice(tr("Export cable models"), tr("No cable model yet: use Surfaces > Reduce to cable models first."));
    return;
  }
  ops::CableRunOptions options;
  options.microns_per_unit = doc_.series().units.empty() ? 1.0 : microns_per_unit(doc_.series().units);
  options.source = std::filesystem::path(doc_.series().source_path).filename().string();
  options.command = "the Ultramesh app";
  try {
    const ops::CableRunResult result = ops::cable_result_of(models, options.microns_per_unit);
    ops::write_cable_outputs(result, meshes, dir.toStdString(), options);
  } catch (const Error& e) {
    stop_with(tr("Export cable models"), QString::fromStdString(e.what()));
    return;
  }
  const QString text = tr("Exported %1 cable models to %2").arg(models.size()).arg(dir);
  std::fprintf(stderr, "%s\n", qPrintable(text));
  say(text);
  if (then) then();
}

namespace {

struct QualityRow {
  std::string name;
  std::size_t triangles = 0, vertices = 0;
  MeshQuality quality;
};

std::vector<QualityRow> quality_rows(const DocumentState& state) {
  std::vector<QualityRow> rows;
  for (const auto& [id, o] : state.objects)
    if (o->mesh) rows.push_back({o->name, o->mesh->num_triangles(), o->mesh->num_vertices(), measure_quality(*o->mesh)});
  return rows;
}

}  // namespace

std::string MainWindow::quality_csv() const {
  // The keys of `ultramesh-cli quality --json`, so a script reads both alike.
  std::string out = "object,triangles,vertices,min_angle_deg,mean_min_angle_deg,max_angle_deg,mean_max_angle_deg,"
                    "q_min,q_mean,ratio_median,ratio_mean,ratio_max,fraction_ratio_at_most_2,degenerate\n";
  char line[512];
  for (const QualityRow& r : quality_rows(doc_.state())) {
    const MeshQuality& q = r.quality;
    std::snprintf(line, sizeof line, ",%zu,%zu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%zu\n",
                  r.triangles, r.vertices, q.min_angle_deg, q.mean_min_angle_deg, q.max_angle_deg, q.mean_max_angle_deg,
                  q.q_min, q.q_mean, q.ratio_median, q.ratio_mean, q.ratio_max, q.fraction_ratio_at_most[1], q.degenerate);
    out += ops::csv_field(r.name) + line;
  }
  return out;
}

QDialog* MainWindow::show_quality() {
  const std::vector<QualityRow> rows = quality_rows(doc_.state());
  if (rows.empty()) {
    stop_with_notice(tr("Mesh quality"), tr("No object has a surface yet: use Surfaces > Reconstruct first."));
    return nullptr;
  }
  const QStringList headers{tr("Object"), tr("Triangles"), tr("Min angle"), tr("Mean min"), tr("Max angle"),
                            tr("Mean max"), tr("Q min"), tr("Q mean"), tr("Ratio median"), tr("Ratio max"),
                            tr("Ratio \u2264 2")};
  const TableWindow w =
      table_window(this, tr("Mesh quality (%1 surfaces)").arg(rows.size()),
                   tr("Angles in degrees (Table 6.2); ratio = circumradius / (2 inradius), 1 for an equilateral "
                      "triangle (Fig. 6.11b); Q = (6/\u221a3) inradius / longest edge (eq. 3.7), 1 at best."),
                   headers, tr("Export CSV..."), "quality.csv", tr("CSV (*.csv)"), [this] { return quality_csv(); });
  for (const QualityRow& r : rows) {
    const MeshQuality& q = r.quality;
    auto* it = new QTreeWidgetItem;
    it->setText(0, QString::fromStdString(r.name));
    it->setData(1, Qt::DisplayRole, static_cast<qulonglong>(r.triangles));
    const double values[] = {q.min_angle_deg, q.mean_min_angle_deg, q.max_angle_deg, q.mean_max_angle_deg, q.q_min,
                             q.q_mean, q.ratio_median, q.ratio_max, q.fraction_ratio_at_most[1]};
    for (int c = 0; c < 9; ++c) it->setData(2 + c, Qt::DisplayRole, std::round(values[c] * 1e4) / 1e4);
    if (q.degenerate) it->setToolTip(0, tr("%1 degenerate triangle(s) left out").arg(q.degenerate));
    // Slivers flagged as Table 6.2 would: a smallest angle under 5 degrees.
    if (q.min_angle_deg < 5) it->setForeground(2, QBrush(QColor(200, 60, 40)));
    w.table->addTopLevelItem(it);
  }
  return show_table_window(w);
}

std::string MainWindow::remesh_report_json() const {
  return last_remesh_ ? ops::remesh_json(*last_remesh_, "ultramesh (Surfaces > Remesh)") : std::string();
}

QDialog* MainWindow::show_remesh_report() {
  if (!last_remesh_) {
    stop_with_notice(tr("Remesh report"), tr("Nothing was remeshed yet: use Surfaces > Remesh first."));
    return nullptr;
  }
  const ops::RemeshRun& run = *last_remesh_;
  const QStringList headers{tr("Object"), tr("Samples"), tr("Triangles"), tr("Errors"), tr("H mean"), tr("H RMS"),
                            tr("Q min"), tr("Q ave"), tr("\u03b8 min"), tr("\u03b8 min ave"), tr("Regions"),
                            tr("Certified"), tr("Seconds")};
  const TableWindow w = table_window(
      this, tr("Remesh report: %1 surfaces, %2").arg(run.objects.size()).arg(remesh_method_name(run.options.method)),
      tr("Dissertation Table 3.1's columns for the last remesh. Errors: faces with non-manifold edges or vertices. H: "
         "one-way distance from the surface before to the remeshed one over the bounding-box diagonal (\u00d710\u00b3). "
         "Q = (6/\u221a3) inradius / longest edge (eq. 3.7). Angles in degrees. Certified: closed, manifold, outward, no "
         "self-intersection."),
      headers, tr("Export JSON..."), "remesh.json", tr("JSON (*.json)"),
      // The run shown, even after another remesh or a new file.
      [run = last_remesh_] { return ops::remesh_json(*run, "ultramesh (Surfaces > Remesh)"); });
  for (const ops::RemeshedObject& o : run.objects) {
    const RemeshQuality& q = o.result.quality;
    auto* it = new QTreeWidgetItem;
    it->setText(0, QString::fromStdString(o.name));
    it->setData(1, Qt::DisplayRole, static_cast<qulonglong>(o.samples));
    it->setData(2, Qt::DisplayRole, static_cast<qulonglong>(q.triangles));
    it->setData(3, Qt::DisplayRole, static_cast<qulonglong>(q.errors));
    const double values[] = {1e3 * q.h_mean, 1e3 * q.h_rms, q.q_min, q.q_mean, q.min_angle_deg, q.mean_min_angle_deg};
    for (int c = 0; c < 6; ++c) it->setData(4 + c, Qt::DisplayRole, std::round(values[c] * 1e3) / 1e3);
    if (run.options.method == RemeshMethod::kcvt) it->setData(10, Qt::DisplayRole, static_cast<qulonglong>(o.result.regions));
    it->setText(11, o.rolled_back ? tr("rolled back") : o.certificate.ok() ? tr("yes") : tr("no"));
    if (!o.certificate.ok() && !o.certificate.problems.empty())
      it->setToolTip(11, QString::fromStdString(o.certificate.problems.front()));
    if (o.result.self_intersections_repaired > 0)
      it->setToolTip(11, tr("%1 self-intersecting triangle pair(s) repaired").arg(o.result.self_intersections_repaired));
    it->setData(12, Qt::DisplayRole,
                std::round((o.result.density_seconds + o.result.segmentation_seconds + o.result.remesh_seconds) * 100) / 100);
    if (q.errors > 0) it->setForeground(3, QBrush(QColor(200, 60, 40)));
    if (!o.certificate.ok()) it->setForeground(11, QBrush(QColor(200, 60, 40)));
    w.table->addTopLevelItem(it);
  }
  return show_table_window(w);
}

void MainWindow::build_extracellular_space(const EcsBox& box, std::function<void()> then) {
  auto snapshot = doc_.snapshot();
  const auto surfaces = surfaces_or_say(*snapshot, tr("Extracellular space"));
  if (!surfaces) return;
  const auto meshes = surfaces->meshes;
  ecs_box_ = box;
  auto run = std::make_shared<ops::EcsRun>();
  tasks_->run(tr("Building the extracellular space of %1 objects").arg(meshes->size()),
              [meshes, run, box](Progress& progress) { *run = ops::ecs_run(*meshes, box, progress); },
              [this, snapshot, run, then](const QString& error) {
                if (ended_without_result(error, tr("Extracellular space cancelled"), tr("Extracellular space failed"))) return;
                if (doc_.snapshot() != snapshot) {
                  say(tr("The surfaces changed while the extracellular space was built; build it again"));
                  return;
                }
                ecs_ = run;
                view3d_->set_extracellular_space(std::make_shared<const SurfaceMesh>(run->result.ecs), run->result.ecs_region);
                const EcsResult& r = run->result;
                const QString text =
                    tr("Extracellular space: volume %1 (%2 % of the box), %3 triangles, %4; %5 objects inside, %6 outside")
                        .arg(r.ecs_volume, 0, 'g', 6)
                        .arg(100 * r.ecs_volume / r.box_volume, 0, 'f', 1)
                        .arg(r.ecs.num_triangles())
                        .arg(run->ok() ? tr("certified") : tr("NOT certified"))
                        .arg(r.clipped.size())
                        .arg(r.outside.size());
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                if (!run->ok())
                  note_problem(tr("Extracellular space"), QString::fromStdString(ops::ecs_summary(*run)));
                if (then) then();
              });
}

std::string MainWindow::selected_name() const {
  const auto items = objects_->selectedItems();
  return items.isEmpty() ? std::string() : items.front()->text(0).toStdString();
}

namespace {
/// The status line of a computed diagram: its cells, tree, size, time and separation.
QString diagram_summary(const GvdDiagram& gvd, const QString& title) {
  const GvdStatistics& st = gvd.statistics();
  const bool planar = gvd.dimension() == 2;
  return QObject::tr("%1: %2 cells, %3 depth %4, %5 leaves, %6 MB, %7 %8, %9 s; %10")
      .arg(title)
      .arg(gvd.object_names().size())
      .arg(planar ? QObject::tr("quadtree") : QObject::tr("octree"))
      .arg(st.depth_reached)
      .arg(st.leaves)
      .arg(st.memory_bytes / 1048576.0, 0, 'f', 1)
      .arg(gvd.facets().size())
      .arg(planar ? QObject::tr("segments") : QObject::tr("facets"))
      .arg(st.seconds_octree + st.seconds_distance + st.seconds_refinement + st.seconds_surface, 0, 'f', 2)
      .arg(st.separated() ? QObject::tr("every object separated") : QObject::tr("NOT every object separated"));
}
}  // namespace

void MainWindow::compute_gvd(int max_depth, std::function<void()> then) {
  auto snapshot = doc_.snapshot();
  const auto surfaces = surfaces_or_say(*snapshot, tr("Generalized Voronoi diagram"));
  if (!surfaces) return;
  if (surfaces->meshes->size() < 2) {
    stop_with(tr("Generalized Voronoi diagram"), tr("A diagram needs two or more objects with surfaces."));
    return;
  }
  gvd_depth_ = max_depth;
  const auto meshes = surfaces->meshes;
  const auto ids = surfaces->ids;
  auto result = std::make_shared<GvdDiagram>();
  tasks_->run(tr("Generalized Voronoi diagram of %1 objects").arg(meshes->size()),
              [meshes, result, max_depth](Progress& progress) {
                GvdOptions options;
                options.max_depth = max_depth;
                *result = ops::gvd_of_meshes(*meshes, options, progress);
              },
              [this, snapshot, result, ids, meshes, then](const QString& error) {
                if (ended_without_result(error, tr("Generalized Voronoi diagram cancelled"),
                                         tr("Generalized Voronoi diagram failed")))
                  return;
                if (doc_.snapshot() != snapshot) {
                  say(tr("The surfaces changed while the diagram was computed; compute it again"));
                  return;
                }
                gvd_ = result;
                gvd_ids_ = *ids;
                gvd_meshes_ = meshes;
                aligned_ = nullptr;
                aligned_shown_->setEnabled(false);
                view3d_->set_aligned_cells(nullptr, {}, {}, 0);
                const GvdStatistics& st = result->statistics();
                const QString text = diagram_summary(*result, tr("Generalized Voronoi diagram"));
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                gvd_summary_->setText(text);
                refresh_gvd_view();
                if (!st.separated())
                  note_problem(tr("Generalized Voronoi diagram"),
                               tr("%1 finest leaves still meet or touch two objects and %2 leaves border another "
                                  "object's label: those objects touch or are closer than the finest cell. Raise the "
                                  "depth, or reconstruct as a forest (Surfaces > Reconstruct as a forest).")
                                   .arg(st.unresolved_leaves)
                                   .arg(st.unseparated_leaves));
                if (then) then();
              });
}

void MainWindow::set_gvd_view(int rings, double explode) {
  gvd_rings_->blockSignals(true);
  gvd_explode_->blockSignals(true);
  gvd_rings_->setValue(rings);
  gvd_explode_->setValue(static_cast<int>(std::lround(100 * explode)));
  gvd_rings_->blockSignals(false);
  gvd_explode_->blockSignals(false);
  refresh_gvd_view();
}

void MainWindow::refresh_gvd_view() {
  // Which diagram cell is the selected object's, if any.
  std::int32_t anchor = -1;
  const std::string selected = selected_name();
  std::map<ObjectId, std::int32_t> cell_of;
  for (std::size_t k = 0; k < gvd_ids_.size(); ++k) cell_of[gvd_ids_[k]] = static_cast<std::int32_t>(k);
  if (gvd_)
    for (std::size_t k = 0; k < gvd_->object_names().size(); ++k)
      if (gvd_->object_names()[k] == selected) anchor = static_cast<std::int32_t>(k);
  const int k_rings = gvd_rings_->value();
  // Explosion distance per ring: the slider's 0-100 % of a quarter of the surfaces' extent.
  Box3 extent;
  for (const auto& [id, o] : doc_.state().objects)
    if (o->mesh && o->visible)
      for (const Vec3& p : o->mesh->positions()) extent.extend(p);
  const double lambda = extent.empty() ? 0 : 0.0025 * gvd_explode_->value() * norm(extent.hi - extent.lo);
  std::vector<int> rings;
  std::vector<Vec3> moved;
  if (gvd_ && anchor >= 0) {
    rings = gvd_->rings_from(anchor);
    if (lambda > 0) moved = gvd_->explode(anchor, lambda);
  }
  std::vector<View3D::Surface> surfaces;
  std::map<std::string, Vec3> contour_offsets;
  std::set<std::int32_t> shown_cells;
  for (const auto& [id, o] : doc_.state().objects) {
    if (!o->mesh || !o->visible) continue;
    const auto it = cell_of.find(id);
    const std::int32_t cell = it == cell_of.end() ? -1 : it->second;
    if (!rings.empty() && k_rings >= 0 && cell >= 0 && (rings[cell] < 0 || rings[cell] > k_rings)) continue;
    if (cell >= 0) shown_cells.insert(cell);
    std::shared_ptr<const SurfaceMesh> mesh = o->mesh;
    if (!moved.empty() && cell >= 0 && norm(moved[cell]) > 0) {
      auto copy = std::make_shared<SurfaceMesh>(*o->mesh);
      for (Vec3& p : copy->positions()) p = p + moved[cell];
      mesh = copy;
      contour_offsets[o->name] = moved[cell];
    }
    surfaces.push_back({o->name, o->color, mesh, o->cable, o->triangle_group});
  }
  view3d_->set_surfaces(surfaces);
  view3d_->set_contour_offsets(std::move(contour_offsets));
  if (!gvd_ || !moved.empty()) {
    // An exploded view moves the objects off their diagram: it is hidden meanwhile.
    view3d_->set_gvd(nullptr, {});
    return;
  }
  std::vector<Color> colour(gvd_->object_names().size(), Color{0.8f, 0.8f, 0.8f});
  for (std::size_t k = 0; k < gvd_ids_.size() && k < colour.size(); ++k) {
    const auto it = doc_.state().objects.find(gvd_ids_[k]);
    if (it != doc_.state().objects.end()) colour[k] = it->second->color;
  }
  std::vector<View3D::GvdTriangle> triangles;
  for (const GvdFacet& f : gvd_->facets()) {
    // With rings: the selected cell's walls; without: every facet between shown objects.
    const bool show = anchor >= 0 && k_rings >= 0 ? (f.inner == anchor || f.outer == anchor)
                                                  : (shown_cells.count(f.inner) && shown_cells.count(f.outer));
    if (show) triangles.push_back({f.v, colour[f.inner == anchor ? f.outer : f.inner]});
  }
  view3d_->set_gvd(std::make_shared<const std::vector<Vec3>>(gvd_->points()), triangles);
}

bool MainWindow::pick_gvd_path(Vec3 from, Vec3 to) {
  gvd_path_found_ = false;
  gvd_pick_->setChecked(true);
  for (Vec3 p : {from, to}) {
    const QPoint at = view3d_->display_position(p);
    view3d_->pick_at(at.x(), at.y());
  }
  const bool both = !gvd_pick_->isChecked();
  gvd_pick_->setChecked(false);
  return both && gvd_path_found_;
}

void MainWindow::gvd_point_picked(Vec3 p) {
  const QString text = QString("%1,%2,%3").arg(p.x, 0, 'g', 8).arg(p.y, 0, 'g', 8).arg(p.z, 0, 'g', 8);
  std::fprintf(stderr, "Picked %s for the path's %s\n", qPrintable(text), gvd_picked_from_ ? "end" : "start");
  if (!gvd_picked_from_) {
    gvd_from_->setText(text);
    gvd_to_->clear();
    gvd_picked_from_ = true;
    say(tr("Path start %1: now click its end").arg(text));
    return;
  }
  gvd_to_->setText(text);
  gvd_pick_->setChecked(false);  // ends the picking
  Vec3 from;
  const QStringList parts = gvd_from_->text().split(',');
  from = {parts.value(0).toDouble(), parts.value(1).toDouble(), parts.value(2).toDouble()};
  find_gvd_path(from, p);
}

bool MainWindow::find_gvd_path(Vec3 from, Vec3 to) {
  gvd_path_found_ = false;
  if (!gvd_) {
    stop_with_notice(tr("Path on the diagram"), tr("No diagram yet: use Surfaces > Generalized Voronoi diagram first."));
    return false;
  }
  // Start and end on the walls of the cells that hold the points.
  auto cell_points = [this](Vec3 p) {
    std::vector<std::uint32_t> ids;
    const GvdQuery q = gvd_->query(p);
    if (!q.inside) return ids;
    for (const GvdFacet& f : gvd_->facets())
      if (f.inner == q.object || f.outer == q.object) ids.insert(ids.end(), f.v.begin(), f.v.end());
    return ids;
  };
  const GvdPath path = shortest_gvd_path(gvd_->points(), gvd_->edges(), from, to, cell_points(from), cell_points(to));
  if (!path.found) {
    stop_with_notice(tr("Path on the diagram"), tr("No path on the diagram between the two points."));
    view3d_->set_path({});
    return false;
  }
  view3d_->set_path(path.points);
  gvd_path_found_ = true;
  const QString text = tr("Path on the diagram: %1 points, length %2 (%3 and %4 of it from the points onto the diagram)")
                           .arg(path.points.size())
                           .arg(path.length, 0, 'g', 6)
                           .arg(path.snap_from, 0, 'g', 4)
                           .arg(path.snap_to, 0, 'g', 4);
  std::fprintf(stderr, "%s\n", qPrintable(text));
  say(text);
  return true;
}

void MainWindow::export_gvd(const QString& path, std::function<void()> then) {
  if (!gvd_) {
    stop_with_notice(tr("Export generalized Voronoi diagram"), tr("No diagram yet."));
    return;
  }
  if (write_diagram(*gvd_, gvd_depth_, path, tr("Export generalized Voronoi diagram")) && then) then();
}

bool MainWindow::write_diagram(const GvdDiagram& gvd, int max_depth, const QString& path, const QString& title) {
  try {
    ops::write_gvd(gvd, path.toStdString());
    const std::filesystem::path report = std::filesystem::path(path.toStdString()).parent_path() / "report.json";
    GvdOptions options;
    options.max_depth = max_depth;
    io::write_file(report, ops::gvd_report_json(gvd, options, "the Ultramesh app", doc_.series().name, 0));
    say(tr("Generalized Voronoi diagram written to %1 (report in %2)")
                         .arg(path, QString::fromStdString(report.string())));
    return true;
  } catch (const Error& e) {
    stop_with(title, QString::fromStdString(e.what()));
    return false;
  }
}

void MainWindow::export_section_gvd(const QString& path, std::function<void()> then) {
  if (!section_gvd_) {
    stop_with_notice(tr("Export section Voronoi diagram"), tr("No diagram yet."));
    return;
  }
  if (write_diagram(*section_gvd_, section_gvd_depth_, path, tr("Export section Voronoi diagram")) && then) then();
}

void MainWindow::compute_section_gvd(int max_depth, std::function<void()> then) {
  auto snapshot = doc_.snapshot();
  const int position = section_view_->current_section();
  const Series& series = *snapshot->series;
  if (position < 0 || position >= static_cast<int>(series.sections.size())) {
    stop_with_notice(tr("Voronoi diagram of this section"), tr("No section shown."));
    return;
  }
  const int number = series.sections[static_cast<std::size_t>(position)].index;
  section_gvd_depth_ = max_depth;
  auto result = std::make_shared<GvdDiagram>();
  tasks_->run(tr("Voronoi diagram of section %1").arg(number),
              [snapshot, number, result, max_depth](Progress& progress) {
                GvdOptions options;
                options.max_depth = max_depth;
                *result = ops::gvd_of_section(*snapshot->series, number, options, progress);
              },
              [this, snapshot, result, position, number, then](const QString& error) {
                if (ended_without_result(error, tr("Voronoi diagram of the section cancelled"),
                                         tr("Voronoi diagram of the section failed")))
                  return;
                if (doc_.snapshot() != snapshot) {
                  say(tr("The contours changed while the diagram was computed; compute it again"));
                  return;
                }
                section_gvd_ = result;
                // Each segment in the colour of one of its two cells (the object's trace colour).
                std::map<std::string, Color> colour_of;
                for (const Contour& c : snapshot->series->sections[static_cast<std::size_t>(position)].contours)
                  colour_of.emplace(c.name, c.border);
                const auto& names = result->object_names();
                const auto& points = result->points();
                std::vector<SectionView::Bisector> segments;
                segments.reserve(result->facets().size());
                for (const GvdFacet& f : result->facets()) {
                  const std::int32_t cell = f.inner >= 0 ? f.inner : f.outer;
                  const auto it = cell < 0 ? colour_of.end() : colour_of.find(names[static_cast<std::size_t>(cell)]);
                  const Vec3 a = points[f.v[0]], b = points[f.v[1]];
                  segments.push_back({{a.x, a.y}, {b.x, b.y}, it == colour_of.end() ? Color{0.8f, 0.8f, 0.8f} : it->second});
                }
                section_view_->set_bisectors(position, std::move(segments));
                const GvdStatistics& st = result->statistics();
                const QString text = diagram_summary(*result, tr("Voronoi diagram of section %1").arg(number));
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                if (!st.separated())
                  note_problem(tr("Voronoi diagram of this section"),
                               tr("%1 finest leaves still meet or touch two objects: their contours touch, overlap or "
                                  "are closer than the finest cell. Curate the contours first (Contours > Curate), "
                                  "or raise the depth.")
                                   .arg(st.unresolved_leaves + st.unseparated_leaves));
                if (then) then();
              });
}

void MainWindow::compute_aligned_cells(std::function<void()> then) {
  if (!gvd_ || !gvd_meshes_) {
    // The cells are made from the diagram: compute it first, at the depth last asked for.
    if (!surfaces_or_say(doc_.state(), tr("Aligned cells"))) return;
    compute_gvd(gvd_depth_, [this, then] {
      if (gvd_) compute_aligned_cells(then);
    });
    return;
  }
  if (gvd_->dimension() != 3) {
    stop_with(tr("Aligned cells"), tr("Aligned cells need the diagram of the surfaces."));
    return;
  }
  const auto gvd = gvd_;
  const auto meshes = gvd_meshes_;
  auto result = std::make_shared<AlignedCells>();
  tasks_->run(tr("Aligned cells of %1 objects").arg(meshes->size()),
              [gvd, meshes, result](Progress& progress) {
                *result = ops::aligned_cells_of(*meshes, *gvd, AlignedCellOptions{}, progress);
              },
              [this, gvd, result, then](const QString& error) {
                if (ended_without_result(error, tr("Aligned cells cancelled"), tr("Aligned cells failed"))) return;
                if (gvd_ != gvd) {
                  say(tr("The diagram changed while the cells were made; make them again"));
                  return;
                }
                aligned_ = result;
                const AlignedCellStatistics& st = result->statistics;
                const QString text =
                    tr("Aligned cells: %1 cells from %2 Voronoi cells, %3 meet a boundary, sphericity median %4; %5")
                        .arg(st.cells)
                        .arg(st.voronoi_cells)
                        .arg(st.cells_meeting_boundary)
                        .arg(st.sphericity_median, 0, 'f', 3)
                        .arg(st.aligned() ? tr("every cell aligned")
                                          : tr("%1 cells meet several pieces of a boundary, %2 another object's")
                                                .arg(st.cells_with_several_pieces)
                                                .arg(st.cells_meeting_other_objects));
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                gvd_summary_->setText(gvd_summary_->text().section('\n', 0, 0) + "\n" + text);
                aligned_shown_->setEnabled(true);
                refresh_aligned_view();
                if (then) then();
              });
}

void MainWindow::refresh_aligned_view() {
  if (!aligned_ || !aligned_shown_->isChecked()) {
    view3d_->set_aligned_cells(nullptr, {}, {}, 0);
    return;
  }
  std::vector<Color> object_colour(gvd_ids_.size(), Color{0.8f, 0.8f, 0.8f});
  for (std::size_t k = 0; k < gvd_ids_.size(); ++k) {
    const auto it = doc_.state().objects.find(gvd_ids_[k]);
    if (it != doc_.state().objects.end()) object_colour[k] = it->second->color;
  }
  // All of them would hide one another: the selected object's cells, or else those that meet an
  // object's boundary (where the immersed boundary is), each a little lighter or darker than its
  // neighbours so that they can be told apart.
  std::int32_t selected = -1;
  const std::string name = selected_name();
  for (std::size_t k = 0; k < gvd_->object_names().size(); ++k)
    if (!name.empty() && gvd_->object_names()[k] == name) selected = static_cast<std::int32_t>(k);
  std::vector<std::uint32_t> shown;
  std::vector<Color> colours;
  for (std::size_t i = 0; i < aligned_->cells.size(); ++i) {
    const AlignedCell& c = aligned_->cells[i];
    if (selected >= 0 ? c.object != selected : c.boundary_pieces == 0) continue;
    Color col = c.object >= 0 && static_cast<std::size_t>(c.object) < object_colour.size() ? object_colour[c.object]
                                                                                          : Color{0.8f, 0.8f, 0.8f};
    const float shade = 0.65f + 0.35f * static_cast<float>((i * 2654435761u) % 1000u) / 1000.0f;
    col = {col.r * shade, col.g * shade, col.b * shade};
    shown.push_back(static_cast<std::uint32_t>(i));
    colours.push_back(col);
  }
  view3d_->set_aligned_cells(aligned_, shown, colours, 0.15);
}

void MainWindow::export_aligned_cells(const QString& path, std::function<void()> then) {
  if (!aligned_ || !gvd_) {
    stop_with_notice(tr("Export aligned cells"), tr("No aligned cells yet: Surfaces > Aligned cells."));
    return;
  }
  try {
    ops::write_aligned_cells(*aligned_, path.toStdString());
    const std::filesystem::path report = ops::report_path_for(path.toStdString(), "cells");
    io::write_file(report, ops::aligned_cells_json(*aligned_, *gvd_, AlignedCellOptions{}, {}, "the Ultramesh app",
                                                   doc_.series().name, 0));
    say(tr("Aligned cells written to %1 (report in %2)").arg(path, QString::fromStdString(report.string())));
  } catch (const Error& e) {
    stop_with(tr("Export aligned cells"), QString::fromStdString(e.what()));
    return;
  }
  if (then) then();
}

void MainWindow::export_extracellular_space(const QString& path, std::function<void()> then) {
  if (!ecs_) {
    stop_with_notice(tr("Export extracellular space"), tr("No extracellular space yet."));
    return;
  }
  try {
    ops::write_ecs(*ecs_, path.toStdString(), "the Ultramesh app");
  } catch (const Error& e) {
    stop_with(tr("Export extracellular space"), QString::fromStdString(e.what()));
    return;
  }
  const QString text = tr("Exported the extracellular space to %1").arg(path);
  std::fprintf(stderr, "%s\n", qPrintable(text));
  say(text);
  if (then) then();
}

void MainWindow::ask_and_remesh() {
  const auto set = surfaces_or_say(doc_.state(), tr("Remesh surfaces"));
  if (!set) return;
  std::size_t vertices = 0;
  for (const NamedMesh& m : *set->meshes) vertices += m.mesh.num_vertices();
  QDialog dialog(this);
  dialog.setWindowTitle(tr("Remesh surfaces"));
  auto* form = new QFormLayout(&dialog);
  auto* method = new QComboBox;
  method->addItem(tr("κCVT: segmentation, CVT per region, stitching"), "kcvt");
  method->addItem(tr("CVT, uniform density"), "uniform");
  method->addItem(tr("CVT, density 1/lfs²"), "lfs");
  method->addItem(tr("CVT, density √curvature"), "curvature");
  method->addItem(tr("Isotropic (CGAL)"), "isotropic");
  form->addRow(tr("Method:"), method);
  auto* samples = new QSpinBox;
  samples->setRange(4, 100000000);
  samples->setValue(static_cast<int>(std::max<std::size_t>(4, vertices / 5)));
  samples->setToolTip(tr("Vertices of the result, shared out over the objects by area"));
  form->addRow(tr("Vertices (all objects):"), samples);
  auto* seed = new QSpinBox;
  seed->setRange(1, 1000000);
  seed->setValue(1);
  form->addRow(tr("Seed (the same seed gives the same mesh):"), seed);
  auto* fix = new QSpinBox;
  fix->setRange(0, 50);
  fix->setToolTip(tr("Rounds of a seed added in every Voronoi cell that is not a disk"));
  form->addRow(tr("Topology rounds:"), fix);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, &dialog);
  form->addRow(buttons);
  QObject::connect(buttons, &QDialogButtonBox::accepted, &dialog, &QDialog::accept);
  QObject::connect(buttons, &QDialogButtonBox::rejected, &dialog, &QDialog::reject);
  if (dialog.exec() != QDialog::Accepted) return;
  RemeshOptions options;
  options.method = parse_remesh_method(method->currentData().toString().toStdString());
  options.samples = static_cast<std::size_t>(samples->value());
  options.seed = static_cast<std::uint64_t>(seed->value());
  options.topology_rounds = fix->value();
  remesh_surfaces(options);
}

void MainWindow::ask_and_tetrahedralize() {
  if (!surfaces_or_say(doc_.state(), tr("Tetrahedral mesh"))) return;
  QDialog dialog(this);
  dialog.setWindowTitle(tr("Tetrahedral mesh (TetGen)"));
  auto* form = new QFormLayout(&dialog);
  auto* with_ecs = new QCheckBox(tr("Mesh the extracellular space too (Surfaces > Extracellular space)"));
  with_ecs->setChecked(ecs_ != nullptr);
  with_ecs->setEnabled(ecs_ != nullptr);
  form->addRow(with_ecs);
  auto* radius_edge = new QDoubleSpinBox;
  radius_edge->setRange(0, 100);
  radius_edge->setDecimals(2);
  radius_edge->setValue(2.0);
  radius_edge->setSpecialValueText(tr("none (no quality refinement)"));
  radius_edge->setToolTip(tr("tetgen -q: the largest radius-edge ratio of a tetrahedron. Refinement can take long on "
                             "large packed regions; 0 keeps the constrained Delaunay mesh."));
  form->addRow(tr("Largest radius-edge ratio:"), radius_edge);
  auto* max_volume = new QLineEdit;
  max_volume->setPlaceholderText(tr("no bound"));
  max_volume->setToolTip(tr("tetgen -a: the largest tetrahedron volume, series units cubed"));
  form->addRow(tr("Largest tetrahedron volume:"), max_volume);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Ok | QDialogButtonBox::Cancel, &dialog);
  form->addRow(buttons);
  QObject::connect(buttons, &QDialogButtonBox::accepted, &dialog, &QDialog::accept);
  QObject::connect(buttons, &QDialogButtonBox::rejected, &dialog, &QDialog::reject);
  if (dialog.exec() != QDialog::Accepted) return;
  ops::TetOptions options;
  options.radius_edge = radius_edge->value();
  if (!max_volume->text().trimmed().isEmpty()) {
    bool ok = false;
    options.max_volume = max_volume->text().toDouble(&ok);
    if (!ok || options.max_volume <= 0) {
      QMessageBox::warning(this, tr("Tetrahedral mesh"), tr("'%1' is not a positive volume").arg(max_volume->text()));
      return;
    }
  }
  const QString dir = QFileDialog::getExistingDirectory(this, tr("Folder to write the tetrahedral mesh into"));
  if (!dir.isEmpty()) tetrahedralize(dir, with_ecs->isChecked(), options);
}

void MainWindow::tetrahedralize(const QString& dir, bool with_ecs, const ops::TetOptions& options, std::function<void()> then) {
  const SurfaceSet surfaces = surfaces_of(doc_.state());
  const auto meshes = surfaces.meshes;
  if (with_ecs && !ecs_) {
    stop_with_notice(tr("Tetrahedral mesh"), tr("No extracellular space yet: use Surfaces > Extracellular space first."));
    return;
  }
  const std::shared_ptr<const ops::EcsRun> ecs = with_ecs ? ecs_ : nullptr;
  auto mesh = std::make_shared<ops::TetMesh>();
  const std::string outdir = dir.toStdString();
  tasks_->run(with_ecs ? tr("TetGen: the extracellular space and %1 objects").arg(ecs->result.clipped.size())
                       : tr("TetGen: %1 objects").arg(meshes->size()),
              [meshes, ecs, options, outdir, mesh](Progress& progress) {
                *mesh = ops::tetrahedralize(*meshes, ecs.get(), options, outdir, "the Ultramesh app", progress);
              },
              [this, mesh, dir, then](const QString& error) {
                if (ended_without_result(error, tr("Tetrahedral mesh cancelled (tetgen stopped)"), tr("Tetrahedral mesh failed")))
                  return;
                const QString text = tr("Tetrahedral mesh: %1 tetrahedra in %2 regions, %3 boundary faces, in %4 s; "
                                        "written to %5")
                                         .arg(mesh->tets.size()).arg(mesh->regions.size()).arg(mesh->faces.size())
                                         .arg(mesh->seconds, 0, 'f', 1).arg(dir);
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                if (then) then();
              });
}

void MainWindow::grow_patch(const QString& name, std::uint32_t triangle, Vec3 at, double radius, std::function<void()> then) {
  std::shared_ptr<const SurfaceMesh> mesh;
  ObjectId id = 0;
  for (const auto& [oid, o] : doc_.state().objects)
    if (o->name == name.toStdString() && o->mesh) mesh = o->mesh, id = oid;
  if (!mesh || triangle >= mesh->num_triangles()) {
    stop_with_notice(tr("Geodesic patch"), tr("%1 has no surface to measure a patch on.").arg(name));
    return;
  }
  auto result = std::make_shared<GeodesicPatch>();
  tasks_->run(tr("Geodesic patch of %1").arg(name),
              [mesh, triangle, at, radius, result](Progress&) { *result = geodesic_patch(*mesh, triangle, at, radius); },
              [this, mesh, id, at, radius, result, name, then](const QString& error) {
                if (ended_without_result(error, tr("Patch cancelled"), tr("Geodesic patch failed"))) return;
                picked_patch_ = PickedPatch{id, mesh, at, radius, std::move(*result)};
                view3d_->set_patch(mesh, picked_patch_->patch.triangles);
                refresh_measurements();
                const GeodesicPatch& p = picked_patch_->patch;
                const QString text = tr("Patch of %1 within %2 of (%3, %4, %5): area %6, volume %7, %8 triangles, "
                                        "%9 boundary loop(s)")
                                         .arg(name)
                                         .arg(radius)
                                         .arg(at.x, 0, 'g', 6)
                                         .arg(at.y, 0, 'g', 6)
                                         .arg(at.z, 0, 'g', 6)
                                         .arg(p.area, 0, 'g', 8)
                                         .arg(p.volume, 0, 'g', 8)
                                         .arg(p.triangles.size())
                                         .arg(p.boundary_loops);
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                if (then) then();
              });
}

bool MainWindow::pick_patch(const QString& name, Vec3 near, double radius, std::function<void()> then) {
  for (const auto& [id, o] : doc_.state().objects)
    if (o->name == name.toStdString() && o->mesh) {
      const auto [triangle, on_surface] = nearest_triangle(*o->mesh, near);
      patch_radius_->setValue(radius);
      select_object(name);
      grow_patch(name, triangle, on_surface, radius, std::move(then));
      return true;
    }
  return false;
}

void MainWindow::pick_surface(const QString& name, double z, long triangle) {
  select_object(name);
  // With a cable model, the clicked triangle's section joins the measurements.
  picked_section_ = {0, -1};
  for (const auto& [id, o] : doc_.state().objects)
    if (o->name == name.toStdString() && o->cable && triangle >= 0 &&
        static_cast<std::size_t>(triangle) < o->cable->triangle_section.size())
      picked_section_ = {id, o->cable->triangle_section[static_cast<std::size_t>(triangle)]};
  refresh_measurements();
  // The section whose plane is nearest the picked point.
  const Series& s = doc_.series();
  int best = -1;
  for (std::size_t i = 0; i < s.sections.size(); ++i)
    if (best < 0 || std::abs(s.sections[i].z - z) < std::abs(s.sections[static_cast<std::size_t>(best)].z - z))
      best = static_cast<int>(i);
  if (best >= 0) go_to_section(best);
  section_view_->set_selected_object(name.toStdString());
  say(tr("Picked the surface of %1 near section %2")
                       .arg(name)
                       .arg(best >= 0 ? s.sections[static_cast<std::size_t>(best)].index : 0));
}

}  // namespace um::ui

namespace um::ui {

namespace {
constexpr std::size_t kTreeSamples = std::size_t{64} << 20;

/// What the Volume panel shows beside a new volume: its contour spectrum and (up to
/// kTreeSamples: about 44 bytes a sample while it runs) its contour tree with each sample's arc.
/// Stages of weight 0.2 and 0.3 of the caller's progress.
void analyse_volume(const ScalarVolume& volume, ContourSpectrum& spectrum, ContourTree& tree, Progress& progress) {
  progress.begin_stage("contour spectrum", 0.2);
  spectrum = compute_contour_spectrum(volume, {}, progress);
  progress.begin_stage("contour tree", 0.3);
  if (volume.num_samples() > kTreeSamples) return;
  ContourTreeOptions options;
  options.arc_of_samples = true;
  Progress inner;
  inner.follow_cancellation_of(&progress);
  tree = compute_contour_tree(volume, options, inner);
}
}  // namespace

void MainWindow::compute_sdf(double spacing, std::function<void()> then) {
  const auto set = surfaces_or_say(doc_.state(), tr("Signed distance volume"));
  if (!set) return;
  const auto meshes = set->meshes;
  auto volume = std::make_shared<ScalarVolume>();
  auto spectrum = std::make_shared<ContourSpectrum>();
  auto tree = std::make_shared<ContourTree>();
  auto warnings = std::make_shared<std::vector<std::string>>();
  const std::string units = doc_.series().units.empty() ? "microns" : doc_.series().units;
  const std::string source = doc_.series().name;
  tasks_->run(tr("Signed distance volume of %1 objects").arg(meshes->size()),
              [meshes, volume, spectrum, tree, warnings, spacing, units, source](Progress& progress) {
                SdfOptions options;
                options.spacing = spacing;
                progress.set_total_weight(1.5);
                SdfResult r = signed_distance_volume(*meshes, options, progress);
                r.volume.units = units;
                r.volume.source = source;
                r.volume.command = "the Ultramesh app: Volume > Signed distance, spacing " + std::to_string(spacing);
                *warnings = r.warnings;
                *volume = std::move(r.volume);
                analyse_volume(*volume, *spectrum, *tree, progress);
              },
              [this, volume, spectrum, tree, warnings, then](const QString& error) {
                if (ended_without_result(error, tr("Signed distance volume cancelled"), tr("Signed distance volume failed")))
                  return;
                for (const auto& w : *warnings) note_problem(tr("Signed distance volume"), QString::fromStdString(w));
                adopt_volume(volume, spectrum, tree, tr("signed distance of %1 objects").arg(volume->label_names.empty() ? 1 : volume->label_names.size()));
                if (then) then();
              });
}

void MainWindow::open_volume(const QString& path, std::function<void()> then, std::optional<std::array<double, 3>> voxel) {
  auto volume = std::make_shared<ScalarVolume>();
  auto spectrum = std::make_shared<ContourSpectrum>();
  auto tree = std::make_shared<ContourTree>();
  auto warnings = std::make_shared<std::vector<std::string>>();
  const std::string file = path.toStdString();
  tasks_->run(tr("Opening %1").arg(QFileInfo(path).fileName()),
              [volume, spectrum, tree, warnings, file, voxel](Progress& progress) {
                progress.set_total_weight(1.5);
                *volume = read_volume_any(file, "", voxel.value_or(std::array<double, 3>{1, 1, 1}), true, *warnings,
                                          progress, voxel.has_value());
                analyse_volume(*volume, *spectrum, *tree, progress);
              },
              [this, volume, spectrum, tree, warnings, path, then](const QString& error) {
                if (ended_without_result(error, tr("Opening the volume cancelled"), tr("Cannot open the volume"))) return;
                for (const auto& w : *warnings) note_problem(tr("Open volume"), QString::fromStdString(w));
                adopt_volume(volume, spectrum, tree, QFileInfo(path).fileName());
                if (then) then();
              });
}

void MainWindow::save_volume(const QString& path, std::function<void()> then) {
  if (!volume_) return stop_with_notice(tr("Save volume"), tr("No volume yet."));
  try {
    write_volume_hdf5(*volume_, path.toStdString());
  } catch (const Error& e) {
    return stop_with(tr("Save volume"), QString::fromStdString(e.what()));
  }
  const QString text = tr("Volume written to %1").arg(path);
  std::fprintf(stderr, "%s\n", qPrintable(text));
  say(text);
  if (then) then();
}

void MainWindow::adopt_volume(std::shared_ptr<const ScalarVolume> volume, std::shared_ptr<const ContourSpectrum> spectrum,
                              std::shared_ptr<const ContourTree> tree, const QString& what) {
  volume_ = std::move(volume);
  spectrum_ = std::move(spectrum);
  tree_ = std::move(tree);
  selected_branch_ = kNoArc;
  const auto [lo, hi] = volume_->finite_range();
  const auto& d = volume_->dims;
  const QString summary = tr("%1: %2 x %3 x %4 samples every %5 %6; %7 from %8 to %9")
                              .arg(what)
                              .arg(d[0])
                              .arg(d[1])
                              .arg(d[2])
                              .arg(volume_->spacing.x, 0, 'g', 4)
                              .arg(QString::fromStdString(volume_->units))
                              .arg(QString::fromStdString(volume_->field))
                              .arg(lo, 0, 'g', 4)
                              .arg(hi, 0, 'g', 4);
  std::fprintf(stderr, "Volume: %s\n", qPrintable(summary));
  volume_lo_ = lo;
  volume_hi_ = hi;
  volume_panel_->set_volume(summary, lo, hi, spectrum_, volume_->field == "distance");
  simplify_tree(volume_panel_->persistence_fraction());
  view3d_->set_volume(volume_, volume_panel_->transfer_function(), volume_panel_->rendering_shown());
  refresh_isosurface();
}

void MainWindow::set_isovalue(double v) {
  volume_panel_->set_isovalue(v);
  refresh_isosurface();
}

void MainWindow::set_volume_rendering(bool on) {
  if (volume_panel_->rendering_shown() != on) volume_panel_->set_rendering_shown(on);  // emits back here once
  if (volume_) view3d_->set_volume(volume_, volume_panel_->transfer_function(), on);
}

void MainWindow::set_tree_persistence(double fraction) {
  simplify_tree(fraction);
  refresh_isosurface();
}

void MainWindow::simplify_tree(double fraction) {
  if (!tree_ || tree_->nodes.empty()) {
    simple_tree_ = nullptr;
    volume_panel_->tree_view()->set_tree(nullptr, volume_lo_, volume_hi_);
    if (volume_ && volume_->num_samples() > kTreeSamples)
      say(tr("The contour tree is not computed in the app past %1 M samples (ultramesh-cli contour-tree "
                          "computes it)").arg(kTreeSamples >> 20));
    return;
  }
  simple_tree_ = std::make_shared<SimplifiedContourTree>(
      simplify_contour_tree(*tree_, fraction * (volume_hi_ - volume_lo_)));
  selected_branch_ = kNoArc;
  volume_panel_->tree_view()->set_tree(simple_tree_, volume_lo_, volume_hi_);
  std::fprintf(stderr, "Contour tree: %zu nodes, %zu arcs (%zu before pruning branches shorter than %g)\n",
               simple_tree_->nodes.size(), simple_tree_->arcs.size(), tree_->arcs.size(),
               fraction * (volume_hi_ - volume_lo_));
}

bool MainWindow::select_branch(std::uint32_t arc) {
  if (!simple_tree_ || arc >= simple_tree_->arcs.size()) return false;
  selected_branch_ = arc;
  volume_panel_->tree_view()->set_selected(arc);
  const auto& a = simple_tree_->arcs[arc];
  const double top = simple_tree_->nodes[a.upper].value, bottom = simple_tree_->nodes[a.lower].value;
  const double v = volume_panel_->isovalue();
  if (!(bottom < v && v <= top)) volume_panel_->set_isovalue(0.5 * (top + bottom));
  refresh_isosurface();
  return true;
}

void MainWindow::show_isosurface(bool on) {
  volume_panel_->set_isosurface_shown(on);
  refresh_isosurface();
}

void MainWindow::refresh_isosurface() {
  iso_timer_->stop();
  if (!volume_ || !volume_panel_->isosurface_shown()) {
    isosurface_ = nullptr;
    view3d_->set_isosurface(nullptr, {});
    volume_panel_->set_isosurface_summary({});
    return;
  }
  IsosurfaceOptions options;
  options.value = volume_panel_->isovalue();
  options.vertex_samples = simple_tree_ != nullptr && selected_branch_ != kNoArc;
  Progress progress;
  auto surface = std::make_shared<Isosurface>(extract_isosurface(*volume_, options, progress));
  isosurface_ = surface;
  std::vector<std::uint8_t> highlight;
  QString branch_text;
  if (options.vertex_samples) {
    const std::vector<std::uint32_t> arcs = arcs_of_components(*tree_, *volume_, *surface, options.value);
    std::vector<std::uint8_t> on_branch(arcs.size(), 0);
    std::size_t components = 0;
    for (std::size_t c = 0; c < arcs.size(); ++c)
      if (arcs[c] != kNoArc && simple_tree_->arc_of_original[arcs[c]] == selected_branch_) on_branch[c] = 1, ++components;
    highlight.resize(surface->mesh.num_triangles());
    double area = 0, enclosed = 0;
    const auto& P = surface->mesh.positions();
    for (std::size_t t = 0; t < highlight.size(); ++t) {
      highlight[t] = on_branch[surface->component_of_triangle[t]];
      if (!highlight[t]) continue;
      const auto& tri = surface->mesh.triangles()[t];
      area += 0.5 * norm(cross(P[tri[1]] - P[tri[0]], P[tri[2]] - P[tri[0]]));
      enclosed += dot(P[tri[0]] - volume_->origin, cross(P[tri[1]] - volume_->origin, P[tri[2]] - volume_->origin)) / 6;
    }
    branch_text = tr("; branch %1: %2 component(s), area %3, enclosed volume %4")
                      .arg(selected_branch_)
                      .arg(components)
                      .arg(area, 0, 'g', 6)
                      .arg(enclosed, 0, 'g', 6);
  }
  const QString text = tr("Isosurface at %1: %2 triangles, %3 component(s), area %4, enclosed volume %5 (%6 s)")
                           .arg(options.value, 0, 'g', 5)
                           .arg(surface->mesh.num_triangles())
                           .arg(surface->components)
                           .arg(surface->area, 0, 'g', 6)
                           .arg(surface->volume, 0, 'g', 6)
                           .arg(surface->seconds, 0, 'f', 3) + branch_text;
  std::fprintf(stderr, "%s\n", qPrintable(text));
  volume_panel_->set_isosurface_summary(text);
  view3d_->set_isosurface(std::shared_ptr<const SurfaceMesh>(surface, &surface->mesh), Color{0.86f, 0.76f, 0.56f}, highlight);
}

void MainWindow::save_isosurface(const QString& path, std::function<void()> then) {
  if (!volume_) return stop_with_notice(tr("Save isosurface"), tr("No volume yet."));
  const auto volume = volume_;
  IsosurfaceOptions options;
  options.value = volume_panel_->isovalue();
  auto run = std::make_shared<ops::IsosurfaceRun>();
  const std::string file = path.toStdString();
  tasks_->run(tr("Certifying and saving the isosurface"),
              [volume, options, run, file](Progress& progress) {
                *run = ops::isosurface_of(*volume, options, nullptr, progress);
                const std::filesystem::path out(file);
                ops::write_mesh_file({{out.stem().string(), run->surface.mesh}}, out);
                io::write_file(ops::report_path_for(out, "isosurface"),
                               ops::isosurface_report_json(*run, *volume, options, "the Ultramesh app"));
              },
              [this, run, path, then](const QString& error) {
                if (ended_without_result(error, tr("Saving the isosurface cancelled"), tr("Cannot save the isosurface")))
                  return;
                const QString text = tr("Isosurface written to %1: %2 certificate (closed, manifold, outward, no "
                                        "self-intersections)")
                                         .arg(path, run->certificate.ok() ? tr("PASS") : tr("FAIL"));
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                if (!run->certificate.ok() && !run->certificate.problems.empty())
                  note_problem(tr("Save isosurface"), QString::fromStdString(run->certificate.problems.front()));
                if (then) then();
              });
}


// ---- projects, autosave and recovery ---------------------------------------------------------

namespace {
std::vector<std::shared_ptr<const Object>> objects_of(const DocumentState& state) {
  std::vector<std::shared_ptr<const Object>> objects;
  objects.reserve(state.objects.size());
  for (const auto& [id, o] : state.objects) objects.push_back(o);
  return objects;
}

/// The description beside an autosave file (same name, .json).
QString about_file_of(const QString& umproj) {
  return umproj.left(umproj.size() - static_cast<int>(QString(kProjectExtension).size())) + ".json";
}

void remove_autosave_pair(const QString& umproj) {
  QFile::remove(umproj);
  QFile::remove(about_file_of(umproj));
}

/// Whether a process runs (a zombie, dead but not yet reaped by its parent, does not).
bool process_alive(qint64 pid) {
  if (pid <= 0 || (::kill(static_cast<pid_t>(pid), 0) != 0 && errno != EPERM)) return false;
  QFile stat(QString("/proc/%1/stat").arg(pid));
  if (!stat.open(QIODevice::ReadOnly)) return true;
  const QByteArray text = stat.readAll();
  const int close = text.lastIndexOf(')');  // after the command name, which may hold blanks
  return !(close > 0 && close + 2 < text.size() && text[close + 2] == 'Z');
}

QJsonObject autosave_about(const QString& umproj) {
  QFile f(about_file_of(umproj));
  if (!f.open(QIODevice::ReadOnly)) return {};
  return QJsonDocument::fromJson(f.readAll()).object();
}
}  // namespace

void MainWindow::paint_section_now() { section_view_->viewport()->repaint(); }

void MainWindow::set_images_shown(bool shown) {
  images_action_->setChecked(shown);
  section_view_->set_images_shown(shown);
}

int MainWindow::images_drawn() const { return section_view_->images_drawn(); }

namespace {
QJsonObject timing_json(std::vector<double> ms) {
  QJsonObject o;
  if (ms.empty()) return o;
  std::sort(ms.begin(), ms.end());
  double sum = 0;
  for (double m : ms) sum += m;
  o["frames"] = static_cast<int>(ms.size());
  o["mean_ms"] = sum / static_cast<double>(ms.size());
  o["median_ms"] = ms[ms.size() / 2];
  o["p95_ms"] = ms[std::min(ms.size() - 1, ms.size() * 95 / 100)];
  o["max_ms"] = ms.back();
  return o;
}
}  // namespace

std::string MainWindow::measure_ui(double first_paint_s) {
  using clock = std::chrono::steady_clock;
  auto ms_since = [](clock::time_point t0) { return std::chrono::duration<double, std::milli>(clock::now() - t0).count(); };
  const Series& s = doc_.series();
  QJsonObject out;
  out["series"] = QString::fromStdString(s.name);
  out["sections"] = static_cast<int>(s.sections.size());
  out["first_paint_s"] = first_paint_s;
  // Paging: each section once, as Page Down does; both views paint before the next.
  std::vector<double> step, paint, both;
  std::size_t densest = 0, densest_points = 0;
  for (std::size_t i = 0; i < s.sections.size(); ++i) {
    std::size_t points = 0;
    for (const Contour& c : s.sections[i].contours) points += c.points.size();
    if (points > densest_points) densest = i, densest_points = points;
    const auto t0 = clock::now();
    go_to_section(static_cast<int>(i));
    const auto t1 = clock::now();
    section_view_->viewport()->repaint();
    paint.push_back(ms_since(t1));
    step.push_back(ms_since(t0));
    QCoreApplication::processEvents();  // the 3-D view's frame for this section
    both.push_back(ms_since(t0));
  }
  out["paging"] = timing_json(step);
  out["section_paint"] = timing_json(paint);
  out["paging_with_3d_frame"] = timing_json(both);
  // The densest section, entered from its neighbour again and again.
  std::vector<double> dense_step, dense_paint;
  if (!s.sections.empty()) {
    const int other = densest > 0 ? static_cast<int>(densest) - 1 : std::min<int>(1, static_cast<int>(s.sections.size()) - 1);
    for (int k = 0; k < 20; ++k) {
      go_to_section(other);
      section_view_->viewport()->repaint();
      QCoreApplication::processEvents();
      const auto t0 = clock::now();
      go_to_section(static_cast<int>(densest));
      const auto t1 = clock::now();
      section_view_->viewport()->repaint();
      dense_paint.push_back(ms_since(t1));
      dense_step.push_back(ms_since(t0));
      QCoreApplication::processEvents();
    }
    QJsonObject d = timing_json(dense_step);
    d["section"] = s.sections[densest].index;
    d["contours"] = static_cast<int>(s.sections[densest].contours.size());
    d["points"] = static_cast<int>(densest_points);
    d["section_paint"] = timing_json(dense_paint);
    out["densest_section"] = d;
  }
  // Rotation with the surfaces shown.
  QJsonObject rotation = timing_json(view3d_->render_rotating(60));
  rotation["triangles"] = static_cast<qint64>(view3d_->surface_triangles());
  if (rotation.contains("mean_ms")) rotation["fps"] = 1000.0 / rotation["mean_ms"].toDouble();
  out["rotation"] = rotation;
  out["view_pixels"] = QString("%1x%2").arg(view3d_->width()).arg(view3d_->height());
  out["renderer"] = QString::fromStdString(view3d_->renderer_name());
  out["multisamples"] = view3d_->multisamples();
  return QJsonDocument(out).toJson().toStdString();
}

void MainWindow::undo() {
  if (!doc_.can_undo()) return;
  const QString what = QString::fromStdString(doc_.undo_text());
  doc_.undo();
  say(tr("Undid %1").arg(what));
  std::fprintf(stderr, "Undid %s\n", qPrintable(what));
}

MainWindow::~MainWindow() {
  // An autosave still being written refers to this window; a clean exit leaves no autosave.
  QThreadPool::globalInstance()->waitForDone();
  drop_autosave();
}

void MainWindow::add_recent(const QString& path) {
  QSettings settings;
  QStringList recent = settings.value("recent").toStringList();
  recent.removeAll(path);
  recent.prepend(path);
  while (recent.size() > 10) recent.removeLast();
  settings.setValue("recent", recent);
  refresh_recent_menu();
}

void MainWindow::refresh_title() {
  const bool modified = doc_.snapshot() != saved_state_;
  const QString name = !project_path_.isEmpty() ? QFileInfo(project_path_).fileName()
                       : doc_.series().source_path.empty()
                           ? QString()
                           : QFileInfo(QString::fromStdString(doc_.series().source_path)).fileName();
  setWindowTitle(name.isEmpty() ? QString("Ultramesh") : QString("Ultramesh - %1%2").arg(name, modified ? " *" : ""));
}

std::string MainWindow::project_settings() const {
  QJsonObject o;
  o["section"] = section_view_->current_section();
  o["selected"] = QString::fromStdString(selected_name());
  o["gvd_depth"] = gvd_depth_;
  o["section_gvd_depth"] = section_gvd_depth_;
  return QJsonDocument(o).toJson(QJsonDocument::Compact).toStdString();
}

void MainWindow::apply_project_settings(const std::string& json) {
  const QJsonObject o = QJsonDocument::fromJson(QByteArray::fromStdString(json)).object();
  if (o.contains("gvd_depth")) gvd_depth_ = std::clamp(o["gvd_depth"].toInt(), 1, 30);
  if (o.contains("section_gvd_depth")) section_gvd_depth_ = std::clamp(o["section_gvd_depth"].toInt(), 1, 30);
  if (o.contains("section")) go_to_section(o["section"].toInt());
  if (!o["selected"].toString().isEmpty()) select_object(o["selected"].toString());
}

void MainWindow::open_project(const QString& file, const QString& shown_as, std::function<void()> then) {
  auto result = std::make_shared<ProjectData>();
  const std::string p = file.toStdString();
  tasks_->run(tr("Opening %1").arg(QFileInfo(file).fileName()),
              [result, p](Progress& progress) { *result = read_project(p, progress); },
              [this, result, file, shown_as, then](const QString& error) {
                if (ended_without_result(error, tr("Opening cancelled; nothing changed"), tr("Cannot open"))) return;
                std::size_t meshes = 0;
                for (const Object& o : result->objects) meshes += o.mesh ? 1 : 0;
                doc_.load(std::move(result->series), std::move(result->objects));
                last_remesh_ = nullptr;
                project_path_ = shown_as;
                // A recovered autosave is unsaved work; a project as opened is saved.
                saved_state_ = shown_as == file ? doc_.snapshot() : nullptr;
                if (!shown_as.isEmpty()) add_recent(shown_as);
                apply_project_settings(result->settings);
                refresh_title();
                say(tr("Opened %1: %2 sections, %3 objects, %4 with surfaces")
                                     .arg(file)
                                     .arg(doc_.series().sections.size())
                                     .arg(doc_.state().objects.size())
                                     .arg(meshes));
                std::fprintf(stderr, "%s\n", qPrintable(status_->text()));
                if (then) then();
              });
}

void MainWindow::save_project(const QString& path, std::function<void()> then) {
  QString target = path.isEmpty() ? project_path_ : path;
  if (target.isEmpty()) {
    if (scripted_) return stop_with(tr("Save project"), tr("The project has no file yet: give one."));
    const QString name = QString::fromStdString(doc_.series().name.empty() ? "project" : doc_.series().name);
    target = QFileDialog::getSaveFileName(this, tr("Save project"), name + kProjectExtension,
                                          tr("Ultramesh projects (*.umproj)"));
    if (target.isEmpty()) return;
  }
  if (!target.endsWith(kProjectExtension, Qt::CaseInsensitive)) target += kProjectExtension;
  auto snapshot = doc_.snapshot();
  const std::string settings = project_settings();
  const std::string file = target.toStdString();
  tasks_->run(tr("Saving %1").arg(QFileInfo(target).fileName()),
              [snapshot, settings, file](Progress& progress) {
                write_project(*snapshot->series, objects_of(*snapshot), settings, file, progress);
              },
              [this, snapshot, target, then](const QString& error) {
                if (ended_without_result(error, tr("Saving cancelled; the file is as it was"), tr("Cannot save the project")))
                  return;
                project_path_ = target;
                saved_state_ = snapshot;
                add_recent(target);
                drop_autosave();
                refresh_title();
                const QString text = tr("Saved the project to %1").arg(target);
                std::fprintf(stderr, "%s\n", qPrintable(text));
                say(text);
                if (then) then();
              });
}

void MainWindow::set_autosave_interval(int seconds) {
  autosave_timer_->stop();
  if (seconds > 0) autosave_timer_->start(seconds * 1000);
}

QString MainWindow::autosave_dir() {
  return QStandardPaths::writableLocation(QStandardPaths::AppLocalDataLocation) + "/autosave";
}

QString MainWindow::autosave_file() const {
  return autosave_dir() + QString("/%1%2").arg(QCoreApplication::applicationPid()).arg(kProjectExtension);
}

void MainWindow::drop_autosave() {
  remove_autosave_pair(autosave_file());
  autosaved_state_ = nullptr;
  drop_recovered();
}

void MainWindow::drop_recovered() {
  // Recovered work now lives on in this session's own save or autosave.
  if (!recovered_from_.isEmpty()) remove_autosave_pair(recovered_from_);
  recovered_from_.clear();
}

void MainWindow::autosave() {
  auto snapshot = doc_.snapshot();
  if (autosaving_ || !snapshot || snapshot == saved_state_ || snapshot == autosaved_state_ ||
      (snapshot->series->sections.empty() && snapshot->objects.empty()))
    return;
  autosaving_ = true;
  const QString file = autosave_file();
  QJsonObject about;
  about["pid"] = QCoreApplication::applicationPid();
  about["project"] = project_path_;
  about["source"] = QString::fromStdString(snapshot->series->source_path);
  about["name"] = QString::fromStdString(snapshot->series->name);
  about["saved_at"] = QDateTime::currentDateTime().toString(Qt::ISODate);
  const QByteArray about_text = QJsonDocument(about).toJson();
  const std::string settings = project_settings();
  QThreadPool::globalInstance()->start([this, snapshot, file, about_text, settings] {
    QString error;
    try {
      QDir().mkpath(QFileInfo(file).path());
      NullProgress progress;
      write_project(*snapshot->series, objects_of(*snapshot), settings, file.toStdString(), progress);
      // The description last, so that one always comes with a whole project.
      QSaveFile f(about_file_of(file));
      if (!f.open(QIODevice::WriteOnly) || f.write(about_text) != about_text.size() || !f.commit())
        error = tr("cannot write %1").arg(f.fileName());
    } catch (const std::exception& e) {
      error = QString::fromStdString(e.what());
    }
    QMetaObject::invokeMethod(
        this,
        [this, snapshot, error, file] {
          autosaving_ = false;
          if (!error.isEmpty()) {
            say(tr("Autosave failed: %1").arg(error));
            return;
          }
          autosaved_state_ = snapshot;
          drop_recovered();
          std::fprintf(stderr, "Autosaved to %s\n", qPrintable(file));
        },
        Qt::QueuedConnection);
  });
}

QStringList MainWindow::stale_autosaves() {
  QDir dir(autosave_dir());
  std::vector<std::pair<QString, QString>> found;  // saved_at, file
  for (const QFileInfo& fi : dir.entryInfoList({QString("*") + kProjectExtension}, QDir::Files)) {
    const QJsonObject about = autosave_about(fi.filePath());
    if (about.isEmpty()) continue;  // still being written, or not ours
    const qint64 pid = about["pid"].toVariant().toLongLong();
    if (pid == QCoreApplication::applicationPid() || process_alive(pid)) continue;
    found.emplace_back(about["saved_at"].toString(), fi.filePath());
  }
  std::sort(found.begin(), found.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  QStringList out;
  for (const auto& [when, file] : found) out << file;
  return out;
}

bool MainWindow::recover_autosave(const QString& file, std::function<void()> then) {
  const QStringList stale = stale_autosaves();
  const QString chosen = file.isEmpty() ? (stale.isEmpty() ? QString() : stale.front()) : file;
  if (chosen.isEmpty()) return false;
  const QJsonObject about = autosave_about(chosen);
  open_project(chosen, about["project"].toString(), [this, chosen, about, then] {
    recovered_from_ = chosen;
    saved_state_ = nullptr;  // recovered work is unsaved until saved
    refresh_title();
    const QString text = tr("Recovered the work on %1 autosaved at %2; save it (File > Save project)")
                             .arg(about["name"].toString(), about["saved_at"].toString());
    std::fprintf(stderr, "%s\n", qPrintable(text));
    say(text);
    if (then) then();
  });
  return true;
}

void MainWindow::offer_recovery() {
  const QStringList stale = stale_autosaves();
  if (stale.isEmpty()) return;
  const QJsonObject about = autosave_about(stale.front());
  QMessageBox box(QMessageBox::Question, tr("Recover autosaved work"),
                  tr("Ultramesh stopped without closing while working on %1 (autosaved at %2%3).\n\nRecover that work?")
                      .arg(about["name"].toString(), about["saved_at"].toString(),
                           stale.size() > 1 ? tr("; %1 older autosaves wait too").arg(stale.size() - 1) : QString()),
                  QMessageBox::NoButton, this);
  QPushButton* recover = box.addButton(tr("Recover"), QMessageBox::AcceptRole);
  QPushButton* discard = box.addButton(tr("Discard"), QMessageBox::DestructiveRole);
  box.addButton(tr("Later"), QMessageBox::RejectRole);
  box.exec();
  if (box.clickedButton() == recover) {
    recover_autosave(stale.front());
  } else if (box.clickedButton() == discard) {
    remove_autosave_pair(stale.front());
  }
}

void MainWindow::closeEvent(QCloseEvent* e) {
  if (scripted_ || doc_.snapshot() == saved_state_ || tasks_->busy()) return QMainWindow::closeEvent(e);
  const auto answer = QMessageBox::question(this, tr("Unsaved work"),
                                            tr("The work on %1 is not saved. Save it as a project first?")
                                                .arg(windowTitle().section(" - ", 1).remove(" *")),
                                            QMessageBox::Save | QMessageBox::Discard | QMessageBox::Cancel,
                                            QMessageBox::Save);
  if (answer == QMessageBox::Cancel) return e->ignore();
  if (answer == QMessageBox::Save) {
    e->ignore();
    save_project({}, [this] { close(); });
    return;
  }
  saved_state_ = doc_.snapshot();  // discarded on purpose: no autosave to recover
  QMainWindow::closeEvent(e);
}

}  // namespace um::ui
