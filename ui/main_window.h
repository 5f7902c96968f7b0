#pragma once
// The application window: object list, section viewer and 3-D viewer side by side, a section
// slider, the series summary, File > Open with recent files and drag and drop, undo/redo.
#include <QMainWindow>
#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "algo/curation.h"
#include "algo/aligned_cells.h"
#include "algo/geodesic_patch.h"
#include "algo/gvd.h"
#include "io/mesh_io.h"
#include "model/document.h"
#include "algo/remesh.h"
#include "ops/mesh_ops.h"
#include "ops/reconstruct.h"
#include "ops/simulation_mesh.h"
#include "ops/volume.h"

class QCheckBox;
class QDoubleSpinBox;
class QDialog;
class QLineEdit;
class QPushButton;
class QPlainTextEdit;
class QDockWidget;
class QSlider;
class QSpinBox;
class QTreeWidget;
class QMenu;
class QLabel;
class QTimer;
class QCloseEvent;

namespace um::ui {

class SectionView;
class View3D;
class VolumePanel;
class TaskRunner;

class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  MainWindow();
  /// Opens a series in the background; `then` runs on the GUI thread after success.
  void open_path(const QString& path, std::function<void()> then = {});
  ~MainWindow() override;
  /// File > Save project: the contours, objects with their surfaces and results, and the
  /// panels' settings in one .umproj file (io/project_io.h), written in the background and
  /// atomically; the autosaved copy is dropped once it is saved. Empty `path`: the project's
  /// own path (Save as when it has none). `then` runs after success.
  void save_project(const QString& path, std::function<void()> then = {});
  /// How often unsaved work is autosaved (seconds; 0: never). Default 120.
  void set_autosave_interval(int seconds);
  /// Autosaved work of an Ultramesh that stopped without closing (its process is gone), newest
  /// first: the autosave files.
  static QStringList stale_autosaves();
  /// Opens the newest stale autosave (or `file`), as File > Recover does; false when none.
  bool recover_autosave(const QString& file = {}, std::function<void()> then = {});
  /// At start: asks whether to recover stale autosaves (Recover, Discard, Later).
  void offer_recovery();
  /// Edit > Undo.
  void undo();
  /// A click in the section view at section coordinates (x, y), as the mouse gives it.
  void click_section(double x, double y);
  /// Writes the 3-D view alone as PNG (for the baseline-image test).
  bool save_view3d_png(const QString& path);
  /// The Log panel's text (for scripts: --log-file).
  QString log_text() const;
  /// View > Section images, and how many images the section shown has drawn.
  void set_images_shown(bool shown);
  int images_drawn() const;
  /// Paints the section view now (synchronously), for timing the first painted section.
  void paint_section_now();
  /// The UI benchmark (docs/performance.md): paging through every section (the time from a
  /// section change until both views have painted it, and the section view's own paint), the
  /// densest section shown again and again, and rotating the 3-D view with the surfaces shown;
  /// JSON text with the figures, `first_paint_s` as given.
  std::string measure_ui(double first_paint_s);
  bool scripted() const { return scripted_; }
  void go_to_section(int position);
  /// Reconstructs every object in the background (undoable); `then` runs after success.
  void reconstruct_surfaces(std::function<void()> then = {});
  /// Curates the contours (2-D, every pair of objects at least delta apart on each section) in
  /// the background, as one undoable step; `then` runs after success.
  void curate_contours(double delta, std::function<void()> then = {});
  /// Reconstructs all objects together as a forest with a gap delta, in the background, as one
  /// undoable step: contours curated, every object tiled, objects moved apart along z, each
  /// object certified and the forest certified; each object's state shows both verdicts.
  /// block_slabs > 0: in blocks of that many slabs (ops::reconstruct_in_blocks), in a temporary folder.
  void reconstruct_forest(double delta, std::function<void()> then = {}, int block_slabs = 0);
  /// Writes every object that has a surface into `dir` (ops::export_meshes: obj, off, ply,
  /// stl, or an MCell model with contact regions) in the background; `then` runs after success.
  void export_surfaces(const QString& dir, const QString& format, double contact_distance,
                       std::function<void()> then = {});
  const Document& document() const { return doc_; }
  /// Selects the object of that name in the list (its measurements appear in their panel).
  void select_object(const QString& name);
  /// A click on the surface of `name` at height z, on its triangle `triangle` (as the 3-D view
  /// reports it): selects the object, goes to the nearest section and, when the object has a
  /// cable model, shows the clicked triangle's cable section in the measurements.
  void pick_surface(const QString& name, double z, long triangle);
  /// A click on a surface with a patch radius (the Measurements panel's): the geodesic patch of
  /// `name`'s surface within `radius` of `at` on `triangle` (algo/geodesic_patch), in the
  /// background; drawn over the surface and measured in the panel. `then` runs after success.
  void grow_patch(const QString& name, std::uint32_t triangle, Vec3 at, double radius, std::function<void()> then = {});
  /// The same from coordinates, as a script gives them: the surface point of `name` nearest to
  /// `near`. False when `name` has no surface.
  bool pick_patch(const QString& name, Vec3 near, double radius, std::function<void()> then = {});
  /// Surfaces > Reduce to cable models: every object with a surface, in the background, one
  /// undo step; objects that cannot be reduced are listed.
  void reduce_to_cables(std::function<void()> then = {});
  /// Surfaces > Improve: decimate to `keep` of the triangles (1: none) and improve the
  /// triangles, keeping every pair of objects at least `delta` apart (< 0: not watched).
  void improve_surfaces(double delta, double keep, std::function<void()> then = {});
  /// Surfaces > Remesh: ops::remesh_run on every surface (samples shared out by area) in the
  /// background, one undo step; κCVT's regions are shown in colours.
  void remesh_surfaces(const RemeshOptions& options, std::function<void()> then = {});
  /// Surfaces > Repair: ops::repair_meshes on every surface.
  void repair_surfaces(std::function<void()> then = {});
  /// Surfaces > Mesh quality: the quality table (Table 6.2 angles, r_c/2r_i of Fig. 6.11b, Q of
  /// eq. 3.7) of every surface, as `ultramesh-cli quality` prints it, in a sortable window.
  /// Returns the window (null when no object has a surface).
  QDialog* show_quality();
  /// Surfaces > Remesh report: Table 3.1's columns (errors, H_mean, H_RMS, Q, angles) of each
  /// object of the last remesh, against its surface before, with the segmentation's regions,
  /// the certificate and the time; nullptr (and a notice) when nothing was remeshed yet.
  QDialog* show_remesh_report();
  /// The last remesh's report as `ultramesh-cli remesh` writes it (empty without one).
  std::string remesh_report_json() const;
  /// The quality table of every surface as CSV (what the window's Export CSV writes).
  std::string quality_csv() const;
  /// Surfaces > Extracellular space: the box minus the objects (ops::ecs_run, certified, the
  /// volumes checked) in the background; shown translucent in the 3-D view and kept for
  /// File > Export extracellular space and Surfaces > Tetrahedral mesh until a surface changes.
  void build_extracellular_space(const EcsBox& box, std::function<void()> then = {});
  /// Writes the ECS and the clipped objects (ops::write_ecs: OBJ, .ecs.json, .ecs_regions.ply).
  void export_extracellular_space(const QString& path, std::function<void()> then = {});
  /// Surfaces > Tetrahedral mesh: tetgen on the objects, or with `with_ecs` on the ECS and the
  /// clipped objects, into `dir` (mesh.node/.ele/.face/.vtu, report.json), in the background;
  /// Cancel kills tetgen.
  void tetrahedralize(const QString& dir, bool with_ecs, const ops::TetOptions& options, std::function<void()> then = {});
  /// Surfaces > Generalized Voronoi diagram: ops::gvd_of_meshes on every surface in the
  /// background (octree to `max_depth`); the GVD is drawn over the surfaces, cells in their
  /// objects' colours, and kept until a surface changes. The GVD panel then shows the selected
  /// object's k-ring of neighbours (dual graph) and explodes the view around it.
  void compute_gvd(int max_depth, std::function<void()> then = {});
  /// Contours > Voronoi diagram of this section: the 2-D GVD (quadtree, ops::gvd_of_section) of
  /// the closed contours on the section shown, in the background, drawn over them in the section
  /// view in the cells' colours; `then` runs once it is shown.
  void compute_section_gvd(int max_depth, std::function<void()> then = {});
  /// File > Export section Voronoi diagram: as export_gvd, of the section's diagram.
  void export_section_gvd(const QString& path, std::function<void()> then = {});
  /// File > Export GVD: ops::write_gvd (.obj, .ply or .vtk by the extension) and report.json.
  void export_gvd(const QString& path, std::function<void()> then = {});
  /// Surfaces > Aligned cells: ops::aligned_cells_of the surfaces and the diagram computed from
  /// them (the diagram first when there is none), in the background; the cells are drawn shrunk
  /// towards their centres in their objects' colours and kept until a surface changes.
  void compute_aligned_cells(std::function<void()> then = {});
  /// File > Export aligned cells: ops::write_aligned_cells (.vtu or .obj) and the report beside it.
  void export_aligned_cells(const QString& path, std::function<void()> then = {});
  /// The GVD panel's settings: rings shown around the selected object (-1: all) and the
  /// explosion distance per ring (series units, 0: none).
  void set_gvd_view(int rings, double explode);
  /// The Voronoi cells panel's Path: the shortest path along the GVD between two points (series
  /// units; shortest_gvd_path, the legs from the cells holding the points), drawn in the 3-D
  /// view; the length in the status bar. False (and a note) without a diagram or a path.
  bool find_gvd_path(Vec3 from, Vec3 to);
  /// The panel's Pick, scripted: clicks the 3-D view where the two points appear on screen (what
  /// is hit there, usually a surface in front, gives the ends). True when both clicks hit
  /// something and a path was found between them.
  bool pick_gvd_path(Vec3 from, Vec3 to);
  /// File > Export cable models: NAME.hoc, NAME.swc, NAME_regions.csv, NAME_sections.ply and
  /// report.json into `dir`, as `ultramesh-cli cable` writes them.
  void export_cables(const QString& dir, std::function<void()> then = {});
  /// Volume > Signed distance of the surfaces: signed_distance_volume of every surface at
  /// `spacing` (series units) with the nearest object's labels, and its contour spectrum, in the
  /// background; then shown in the Volume panel and the 3-D view.
  void compute_sdf(double spacing, std::function<void()> then = {});
  /// Volume > Open: an HDF5 volume (our layout or any 3-D dataset), NRRD, a multi-page TIFF or
  /// a folder of images (with `voxel`, microns), in the background (io/volume_io.h).
  void open_volume(const QString& path, std::function<void()> then = {},
                   std::optional<std::array<double, 3>> voxel = std::nullopt);
  /// Volume > Save: the volume as HDF5 (io/volume_io.h).
  void save_volume(const QString& path, std::function<void()> then = {});
  /// The Volume panel's isovalue: the isosurface is extracted again (marching tetrahedra) and its
  /// triangles, components, area and enclosed volume shown.
  void set_isovalue(double v);
  void set_volume_rendering(bool on);
  void show_isosurface(bool on);
  /// The Volume panel's contour tree: select a branch (an arc of the simplified tree). Its
  /// isosurface components are highlighted, and the isovalue moves onto the branch when it is not
  /// on it; the branch's components, area and enclosed volume in the panel. False when there is no
  /// such branch.
  bool select_branch(std::uint32_t arc);
  /// Simplify the contour tree: branches shorter than this fraction of the value range pruned.
  void set_tree_persistence(double fraction);
  /// Volume > Save isosurface: the current isosurface certified (ops::isosurface_of), written as
  /// a mesh file with its report (`<stem>.isosurface.json`) beside it, as `ultramesh-cli
  /// isosurface` writes them.
  void save_isosurface(const QString& path, std::function<void()> then = {});
  /// Run from the command line (--screenshot, --export ...): a failure goes to stderr and ends
  /// the app with exit code 1 instead of a message box that nobody will close.
  void set_scripted(bool scripted) { scripted_ = scripted; }
  /// The Measurements panel as CSV (what Export CSV writes).
  std::string measurements_csv() const { return measurements_table(','); }

 protected:
  void dragEnterEvent(QDragEnterEvent* e) override;
  void dropEvent(QDropEvent* e) override;

 private:
  void build_menus();
  /// The document after a curation: the curated series, objects re-collected with their id,
  /// colour and visibility kept by name; objects whose contours did not change keep their
  /// surface and figures.
  DocumentState state_after_curation(const CurationResult& result) const;
  /// The objects of `state` that have a surface, in document order: copies of their meshes
  /// (named) and their ids, shared so that a background task and its completion can hold them.
  struct SurfaceSet {
    std::shared_ptr<std::vector<NamedMesh>> meshes = std::make_shared<std::vector<NamedMesh>>();
    std::shared_ptr<std::vector<ObjectId>> ids = std::make_shared<std::vector<ObjectId>>();
  };
  static SurfaceSet surfaces_of(const DocumentState& state);
  /// surfaces_of(state), or none after telling the user (a box titled `title`) that no object
  /// has a surface yet.
  std::optional<SurfaceSet> surfaces_or_say(const DocumentState& state, const QString& title);
  /// Figures of a reconstructed object (area, volume, genus, certificate).
  static SurfaceFigures figures_of(const ops::ObjectReport& r);
  /// "certified" or "not certified", and after a forest reconstruction "; apart" or how many
  /// neighbours are too close: the State column of the object list and the measurements.
  static QString state_text(const SurfaceFigures& f);
  /// File > Export surfaces: the format, the contact distance and the folder, then the export.
  void ask_and_export();
  /// The remesh dialog: method, vertices, seed, topology rounds; then remesh_surfaces.
  void ask_and_remesh();
  /// The tetrahedral-mesh dialog: ECS or not, the bounds, the folder; then tetrahedralize.
  void ask_and_tetrahedralize();
  /// A failure that ends what was asked: a message box, or when scripted stderr and exit 1.
  void stop_with(const QString& title, const QString& text);
  /// The same with an information box (nothing to work on yet).
  void stop_with_notice(const QString& title, const QString& text);
  /// A problem reported while the operation goes on: a message box, or when scripted stderr.
  void note_problem(const QString& title, const QString& text);
  /// After a background task: a cancellation goes to the status bar, an error to a message box;
  /// true when either happened (the task left no result).
  bool ended_without_result(const QString& error, const QString& when_cancelled, const QString& failure_title);
  void on_document_changed(std::uint32_t mask);
  void refresh_object_list();
  void refresh_recent_menu();
  void set_visibility_of_selected(bool visible);
  std::set<std::string> hidden_names() const;
  void refresh_measurements();
  /// The measurements panel as text: a header row and one row per line, fields separated by `sep`.
  std::string measurements_table(char sep) const;

  Document doc_;
  TaskRunner* tasks_;
  SectionView* section_view_;
  View3D* view3d_;
  QTreeWidget* objects_;
  QTreeWidget* measurements_;
  QLineEdit* filter_;
  QPlainTextEdit* info_;
  QSlider* slider_;
  QSpinBox* section_box_;
  QMenu* recent_menu_;
  QAction* undo_;
  QAction* redo_;
  QLabel* status_;
  /// The Log panel: every status message, warning and error, with its time.
  QPlainTextEdit* log_ = nullptr;
  QDockWidget* log_dock_ = nullptr;
  QDockWidget* volume_dock_ = nullptr;
  /// Shows `text` in the status bar and adds it to the log.
  void say(const QString& text);
  void log(const QString& text);
  /// The extracellular space last built, of the surfaces as they were then (null when none or
  /// when a surface has changed since), and the box last asked for.
  std::shared_ptr<const ops::EcsRun> ecs_;
  std::shared_ptr<const ops::RemeshRun> last_remesh_;  ///< for Surfaces > Remesh report
  std::optional<EcsBox> ecs_box_;
  /// The GVD last computed, of the surfaces as they were then (null when none or stale), with
  /// its objects' ids in its object order, and the panel's controls.
  std::shared_ptr<const GvdDiagram> gvd_;
  std::vector<ObjectId> gvd_ids_;
  std::shared_ptr<const std::vector<NamedMesh>> gvd_meshes_;  ///< the surfaces it was computed from
  int gvd_depth_ = 12;
  /// The 2-D diagram of the section it was computed on (null: none; the section view knows
  /// which) and the depth last asked for.
  std::shared_ptr<const GvdDiagram> section_gvd_;
  int section_gvd_depth_ = 16;
  /// Writes a diagram with its report.json beside; false (said) on failure.
  bool write_diagram(const GvdDiagram& gvd, int max_depth, const QString& path, const QString& title);
  /// The aligned cells of gvd_ (null when none or stale) and whether they are drawn.
  std::shared_ptr<const AlignedCells> aligned_;
  QCheckBox* aligned_shown_ = nullptr;
  void refresh_aligned_view();
  QSpinBox* gvd_rings_ = nullptr;
  QSlider* gvd_explode_ = nullptr;
  QLabel* gvd_summary_ = nullptr;
  QLineEdit* gvd_from_ = nullptr;
  QLineEdit* gvd_to_ = nullptr;
  /// The panel's Pick: the next two points clicked in the 3-D view are the path's ends.
  QPushButton* gvd_pick_ = nullptr;
  QDoubleSpinBox* patch_radius_ = nullptr;
  /// The trace clicked last in the section view (section position, contour index; -1: none).
  std::pair<int, int> picked_contour_{-1, -1};
  /// The geodesic patch picked last, on the object's surface as it was then.
  struct PickedPatch {
    ObjectId id = 0;
    std::shared_ptr<const SurfaceMesh> mesh;
    Vec3 at;
    double radius = 0;
    GeodesicPatch patch;
  };
  std::optional<PickedPatch> picked_patch_;
  QAction* images_action_ = nullptr;
  bool gvd_picked_from_ = false;  ///< while picking: the start is in, the end is next
  bool gvd_path_found_ = false;   ///< the last path asked for was found
  void gvd_point_picked(Vec3 p);
  /// Redraws the surfaces (k-ring, explosion) and the GVD from the panel's settings.
  void refresh_gvd_view();
  /// The name of the first selected object in the list (empty: none).
  std::string selected_name() const;
  bool scripted_ = false;
  /// Projects: the file the document was opened from or saved to ("" when none), the state
  /// last saved there (the document is modified when its state differs), the autosave timer,
  /// the state last autosaved and whether an autosave is being written.
  QString project_path_;
  std::shared_ptr<const DocumentState> saved_state_, autosaved_state_;
  QTimer* autosave_timer_ = nullptr;
  bool autosaving_ = false;
  void autosave();
  void refresh_title();
  /// The panels' settings kept in a project (JSON text) and their return.
  std::string project_settings() const;
  void apply_project_settings(const std::string& json);
  /// This process's autosave file (and its description beside it, .json).
  static QString autosave_dir();
  QString autosave_file() const;
  void drop_autosave();
  /// Removes the stale autosave this session recovered, once its work is saved again.
  void drop_recovered();
  QString recovered_from_;  ///< a stale autosave recovered: dropped once this work is saved or autosaved
  /// Opens a project file in the background; `shown_as` is the path the title and Save use
  /// ("" for a recovered autosave, which has to be saved somewhere new).
  void open_project(const QString& file, const QString& shown_as, std::function<void()> then);
  void add_recent(const QString& path);
  void closeEvent(QCloseEvent* e) override;
  /// The volume shown (null: none), its contour spectrum, the isosurface at the panel's value.
  std::shared_ptr<const ScalarVolume> volume_;
  std::shared_ptr<const ContourSpectrum> spectrum_;
  std::shared_ptr<const Isosurface> isosurface_;
  std::shared_ptr<const ContourTree> tree_;             ///< with each sample's arc
  std::shared_ptr<const SimplifiedContourTree> simple_tree_;
  std::uint32_t selected_branch_ = kNoArc;
  double volume_lo_ = 0, volume_hi_ = 1;
  VolumePanel* volume_panel_ = nullptr;
  QTimer* iso_timer_ = nullptr;  ///< coalesces slider moves into one extraction
  /// A new volume (computed or opened): the panel, the view, the isosurface.
  void adopt_volume(std::shared_ptr<const ScalarVolume> volume, std::shared_ptr<const ContourSpectrum> spectrum,
                    std::shared_ptr<const ContourTree> tree, const QString& what);
  void refresh_isosurface();
  /// The simplified contour tree and its view from tree_ (no isosurface refresh).
  void simplify_tree(double fraction);
  /// The cable section last clicked in the 3-D view: object and section (-1: none).
  std::pair<ObjectId, std::int32_t> picked_section_{0, -1};
};

}  // namespace um::ui
