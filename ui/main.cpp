// ultramesh: the desktop application.
#include <QApplication>
#include <QCommandLineParser>
#include <QSurfaceFormat>
#include <QDialog>
#include <QPointer>
#include <QTimer>
#include <QVTKOpenGLNativeWidget.h>
#include <chrono>
#include <cstdio>

#include "core/errors.h"
#include "main_window.h"

int main(int argc, char** argv) {
  const auto started = std::chrono::steady_clock::now();
  // Must precede the QApplication so the VTK widget gets a core-profile context.
  QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
  QApplication app(argc, argv);
  QApplication::setOrganizationName("Ultramesh");
  QApplication::setApplicationName("Ultramesh");
  QApplication::setApplicationVersion("0.1.0");

  QCommandLineParser parser;
  parser.setApplicationDescription("Ultramesh: analysis-ready models from serial-section tracings.");
  parser.addHelpOption();
  parser.addVersionOption();
  parser.addPositionalArgument("series", "Series to open (.ser, .jser, TrakEM2 .xml, label volume) or surface meshes (.obj, .off, .ply, .stl)");
  QCommandLineOption screenshot("screenshot", "Open the series, go to section N (see --section), save a PNG of the window and quit.", "png");
  QCommandLineOption section("section", "Section position to show first (0-based).", "n", "0");
  QCommandLineOption reconstruct("reconstruct", "Reconstruct the surfaces after opening.");
  QCommandLineOption curate_opt("curate", "Curate the contours after opening (before --reconstruct): every pair of objects at least D apart on each section.", "D");
  parser.addOption(curate_opt);
  QCommandLineOption forest_opt("forest", "Reconstruct all objects together as a forest with gap D after opening (curate, tile, separate, certify), instead of --reconstruct.", "D");
  parser.addOption(forest_opt);
  QCommandLineOption forest_blocks_opt("forest-blocks", "With --forest: reconstruct in blocks of N slabs (as Surfaces > Reconstruct as a forest in blocks).", "N");
  parser.addOption(forest_blocks_opt);
  QCommandLineOption select("select", "Select this object after opening (and reconstructing).", "name");
  parser.addOption(select);
  QCommandLineOption csv("measurements-csv", "With --screenshot: also write the Measurements panel as CSV.", "csv");
  parser.addOption(csv);
  parser.addOption(reconstruct);
  QCommandLineOption export_dir("export", "After --reconstruct: export the surfaces into this folder (as File > Export surfaces).", "dir");
  QCommandLineOption export_format("export-format", "Format for --export: mdl, obj, obj1 (one file), off, ply, stl.", "format", "mdl");
  QCommandLineOption contact("contact-distance", "Contact distance for --export mdl, series units.", "d", "0.03");
  QCommandLineOption cable_dir("cable", "After --reconstruct: reduce the surfaces to cable models and write them into this folder (as Surfaces > Reduce to cable models, then File > Export cable models).", "dir");
  parser.addOption(cable_dir);
  QCommandLineOption improve_opt("improve", "After --reconstruct or --forest: improve the surfaces (as Surfaces > Improve), keeping FRACTION of the triangles and the objects DELTA apart.", "FRACTION:DELTA");
  parser.addOption(improve_opt);
  QCommandLineOption pick("pick", "After --cable: pick triangle T of object NAME as a click in the 3-D view would (its cable section joins the measurements).", "NAME:T");
  parser.addOption(pick);
  QCommandLineOption remesh_opt("remesh", "After --reconstruct (or --forest, --improve), or on opened surface meshes (.obj .off .ply .stl): remesh the surfaces (as Surfaces > Remesh) with METHOD (kcvt, uniform, lfs, curvature, isotropic) to N vertices in all.", "METHOD:N");
  parser.addOption(remesh_opt);
  QCommandLineOption ecs_opt("ecs", "After --improve (or --reconstruct/--forest): build the extracellular space in this box (as Surfaces > Extracellular space).", "X0,Y0,Z0,X1,Y1,Z1");
  parser.addOption(ecs_opt);
  QCommandLineOption ecs_export("ecs-export", "After --ecs: write the space and the clipped objects to this OBJ (as File > Export extracellular space).", "obj");
  parser.addOption(ecs_export);
  QCommandLineOption tetmesh_opt("tetmesh", "After --ecs (or the surfaces): tetrahedralize with tetgen into this folder (as Surfaces > Tetrahedral mesh; with --ecs the space too).", "dir");
  parser.addOption(tetmesh_opt);
  QCommandLineOption radius_edge_opt("radius-edge", "For --tetmesh: tetgen's largest radius-edge ratio (0: no quality refinement).", "r", "2");
  parser.addOption(radius_edge_opt);
  QCommandLineOption quality_shot("quality-screenshot", "With --screenshot: also open Surfaces > Mesh quality and save a PNG of its window.", "png");
  parser.addOption(quality_shot);
  QCommandLineOption remesh_report_shot("remesh-report-screenshot", "With --remesh and --screenshot: also open Surfaces > Remesh report and save a PNG of its window.", "png");
  parser.addOption(remesh_report_shot);
  QCommandLineOption remesh_json_opt("remesh-json", "After --remesh: write the remesh report (Table 3.1's columns per object, as ultramesh-cli remesh writes it) as JSON.", "json");
  parser.addOption(remesh_json_opt);
  QCommandLineOption quality_csv("quality-csv", "With --screenshot: also write the quality table (Surfaces > Mesh quality) as CSV.", "csv");
  parser.addOption(quality_csv);
  QCommandLineOption gvd_opt("gvd", "After the surfaces (and --ecs): compute their generalized Voronoi diagram with the octree down to this depth (as Surfaces > Generalized Voronoi diagram).", "depth");
  parser.addOption(gvd_opt);
  QCommandLineOption gvd_export("gvd-export", "After --gvd: write the diagram (.obj, .ply or .vtk) and report.json beside it (as File > Export generalized Voronoi diagram).", "file");
  parser.addOption(gvd_export);
  QCommandLineOption gvd_rings("gvd-rings", "After --gvd, with --select: show the selected object's neighbours up to K cells away (the Voronoi cells panel's Rings).", "k", "-1");
  parser.addOption(gvd_rings);
  QCommandLineOption gvd_explode("gvd-explode", "After --gvd, with --select: explode the view around the selected object (the panel's Explode, 0-1).", "f", "0");
  parser.addOption(gvd_explode);
  QCommandLineOption gvd_path_opt("gvd-path", "After --gvd: the shortest path along the diagram between two points (as the Voronoi cells panel's Path).", "X,Y,Z:X,Y,Z");
  parser.addOption(gvd_path_opt);
  QCommandLineOption gvd_pick_opt("gvd-pick", "After --gvd: click the 3-D view where these two points appear and take what is hit as the path's ends (as the Voronoi cells panel's Pick).", "X,Y,Z:X,Y,Z");
  parser.addOption(gvd_pick_opt);
  QCommandLineOption section_gvd_opt("section-gvd", "After opening (and --curate): the 2-D generalized Voronoi diagram of the section shown (--section) with the quadtree down to this depth, drawn over its contours (as Contours > Voronoi diagram of this section).", "depth");
  parser.addOption(section_gvd_opt);
  QCommandLineOption section_gvd_export("section-gvd-export", "After --section-gvd: write it (.obj, .ply or .vtk) and report.json beside it (as File > Export section Voronoi diagram).", "file");
  parser.addOption(section_gvd_export);
  QCommandLineOption save_project_opt("save-project", "At the end (after --undo): save the project (contours, objects, surfaces and results) to this .umproj file (as File > Save project).", "file.umproj");
  parser.addOption(save_project_opt);
  QCommandLineOption undo_opt("undo", "At the end, before --save-project: undo the last N steps (as Edit > Undo, N times).", "n", "0");
  parser.addOption(undo_opt);
  QCommandLineOption autosave_opt("autosave-seconds", "Autosave unsaved work this often (0: never; default 120); a stopped session's autosave is offered at the next start.", "s", "120");
  parser.addOption(autosave_opt);
  QCommandLineOption measure_opt("measure-ui", "After everything else: time paging through every section, the densest section and rotating the 3-D view (60 frames), with the time from start to the first painted section, and write them as JSON (docs/performance.md).", "file.json");
  parser.addOption(measure_opt);
  QCommandLineOption size_opt("size", "The window's size in pixels for --screenshot (default 1600x1000).", "WxH", "1600x1000");
  parser.addOption(size_opt);
  QCommandLineOption log_file_opt("log-file", "At the end: write the Log panel (every status message, warning and error, timed) to this file.", "file");
  parser.addOption(log_file_opt);
  QCommandLineOption patch_opt("patch", "At the end (after --undo, before --save-project): the geodesic patch of NAME's surface within R of the surface point nearest X,Y,Z (as a click with the Measurements panel's patch radius); its area and volume join the measurements.", "NAME:X,Y,Z:R");
  parser.addOption(patch_opt);
  QCommandLineOption click_opt("click-section", "At the end, before --measurements-csv: click the section view at section coordinates X,Y (selects the object and the trace there; the trace's area and perimeter join the measurements).", "X,Y");
  parser.addOption(click_opt);
  QCommandLineOption view3d_shot_opt("view3d-screenshot", "With --screenshot: also write the 3-D view alone as PNG (its own pixels, as VTK rendered them).", "png");
  parser.addOption(view3d_shot_opt);
  QCommandLineOption no_images_opt("no-images", "Do not draw the sections' images under the traces (View > Section images off).");
  parser.addOption(no_images_opt);
  QCommandLineOption recover_opt("recover", "Instead of opening a file: open the newest work autosaved by an Ultramesh that stopped without closing (as File > Recover autosaved work), then run the other options.");
  parser.addOption(recover_opt);
  QCommandLineOption aligned_opt("aligned-cells", "After --gvd: make the aligned cells of the surfaces and the diagram and write them (.vtu or .obj) with their report beside (as Surfaces > Aligned cells and File > Export aligned cells).", "file");
  parser.addOption(aligned_opt);
  QCommandLineOption sdf_opt("sdf", "After the surfaces (and --gvd): their signed distance volume at this sample spacing (as Volume > Signed distance of the surfaces).", "spacing");
  parser.addOption(sdf_opt);
  QCommandLineOption volume_opt("volume", "Open this HDF5 volume (as Volume > Open volume), after the series and its surfaces.", "file");
  parser.addOption(volume_opt);
  QCommandLineOption isovalue_opt("isovalue", "With a volume: the isosurface at this value (the Volume panel's isovalue).", "v");
  parser.addOption(isovalue_opt);
  QCommandLineOption volume_render_opt("volume-render", "With a volume: show it by volume rendering (the Volume panel's checkbox).");
  parser.addOption(volume_render_opt);
  QCommandLineOption no_iso_opt("no-isosurface", "With a volume: hide the isosurface (the Volume panel's checkbox), e.g. to see the volume rendering alone.");
  parser.addOption(no_iso_opt);
  QCommandLineOption branch_opt("branch", "With a volume: select this branch of the simplified contour tree (as a click on it in the Volume panel).", "arc");
  parser.addOption(branch_opt);
  QCommandLineOption volume_save_opt("volume-save", "With a volume: write it as HDF5 (as Volume > Save volume).", "file.h5");
  parser.addOption(volume_save_opt);
  QCommandLineOption iso_export_opt("isosurface-export", "With a volume: certify the isosurface and write it with its report (as Volume > Save isosurface).", "mesh");
  parser.addOption(iso_export_opt);
  parser.addOption(export_dir);
  parser.addOption(export_format);
  parser.addOption(contact);
  parser.addOption(screenshot);
  parser.addOption(section);
  parser.process(app);

  um::ui::MainWindow window;
  window.set_autosave_interval(parser.value(autosave_opt).toInt());
  if (parser.isSet(no_images_opt)) window.set_images_shown(false);
  if (parser.isSet(size_opt) || parser.isSet(screenshot)) {
    const QStringList wh = parser.value(size_opt).split('x');
    const int w = wh.value(0).toInt(), h = wh.value(1).toInt();
    if (wh.size() != 2 || w < 320 || h < 240) {
      std::fprintf(stderr, "--size: give WIDTHxHEIGHT in pixels, at least 320x240 (e.g. 1600x1000)\n");
      return 2;
    }
    window.resize(w, h);
  }
  window.show();
  const QStringList args = parser.positionalArguments();
  const bool recover = parser.isSet(recover_opt);
  const int first = parser.value(section).toInt();
  const QString shot = parser.value(screenshot);
  if (!args.isEmpty() || recover) {
    // What the command line asks for, run in the order of the menus once the series is open.
    struct Script {
      int first = 0;
      QString shot, chosen, csv_path, quality_path, exp_dir, exp_format, cab_dir, picked, improve_text;
      QString ecs_box, ecs_path, tet_dir, quality_shot, remesh_text, remesh_shot, remesh_json, gvd_path;
      QString gvd_route, gvd_pick, section_gvd_path, project_out, measure_out, log_out, patch, view3d_shot, click, volume_in, volume_out, iso_out, isovalue, aligned_path;
      double sdf_spacing = 0;
      bool volume_render = false, no_isosurface = false;
      int branch = -1;
      int gvd_depth = 0, gvd_rings = -1, section_gvd_depth = 0, undo = 0;
      double gvd_explode = 0;
      bool rec = false;
      double curate_delta = 0, forest_delta = 0, contact_distance = 0, radius_edge = 2;
      int forest_blocks = 0;
    } script;
    script.first = first;
    script.shot = shot;
    script.rec = parser.isSet(reconstruct);
    script.curate_delta = parser.isSet(curate_opt) ? parser.value(curate_opt).toDouble() : 0.0;
    script.forest_delta = parser.isSet(forest_opt) ? parser.value(forest_opt).toDouble() : 0.0;
    script.forest_blocks = parser.isSet(forest_blocks_opt) ? parser.value(forest_blocks_opt).toInt() : 0;
    script.chosen = parser.value(select);
    script.csv_path = parser.value(csv);
    script.quality_path = parser.value(quality_csv);
    script.quality_shot = parser.value(quality_shot);
    script.exp_dir = parser.value(export_dir);
    script.exp_format = parser.value(export_format);
    script.cab_dir = parser.value(cable_dir);
    script.picked = parser.value(pick);
    script.improve_text = parser.value(improve_opt);
    script.contact_distance = parser.value(contact).toDouble();
    script.ecs_box = parser.value(ecs_opt);
    script.remesh_text = parser.value(remesh_opt);
    script.remesh_shot = parser.value(remesh_report_shot);
    script.remesh_json = parser.value(remesh_json_opt);
    script.ecs_path = parser.value(ecs_export);
    script.tet_dir = parser.value(tetmesh_opt);
    script.radius_edge = parser.value(radius_edge_opt).toDouble();
    script.gvd_depth = parser.isSet(gvd_opt) ? parser.value(gvd_opt).toInt() : 0;
    script.gvd_path = parser.value(gvd_export);
    script.gvd_rings = parser.value(gvd_rings).toInt();
    script.gvd_explode = parser.value(gvd_explode).toDouble();
    script.gvd_route = parser.value(gvd_path_opt);
    script.gvd_pick = parser.value(gvd_pick_opt);
    script.section_gvd_depth = parser.isSet(section_gvd_opt) ? parser.value(section_gvd_opt).toInt() : 0;
    script.section_gvd_path = parser.value(section_gvd_export);
    script.aligned_path = parser.value(aligned_opt);
    script.project_out = parser.value(save_project_opt);
    script.measure_out = parser.value(measure_opt);
    script.log_out = parser.value(log_file_opt);
    script.patch = parser.value(patch_opt);
    script.view3d_shot = parser.value(view3d_shot_opt);
    script.click = parser.value(click_opt);
    script.undo = parser.value(undo_opt).toInt();
    script.sdf_spacing = parser.isSet(sdf_opt) ? parser.value(sdf_opt).toDouble() : 0.0;
    script.volume_in = parser.value(volume_opt);
    script.volume_out = parser.value(volume_save_opt);
    script.iso_out = parser.value(iso_export_opt);
    script.isovalue = parser.value(isovalue_opt);
    script.volume_render = parser.isSet(volume_render_opt);
    script.no_isosurface = parser.isSet(no_iso_opt);
    script.branch = parser.isSet(branch_opt) ? parser.value(branch_opt).toInt() : -1;
    // With an output asked for, nobody is there to close a message box.
    window.set_scripted(!script.shot.isEmpty() || !script.exp_dir.isEmpty() || !script.tet_dir.isEmpty() ||
                        !script.cab_dir.isEmpty() || !script.gvd_path.isEmpty() || !script.section_gvd_path.isEmpty() || !script.volume_out.isEmpty() || !script.project_out.isEmpty() || !script.measure_out.isEmpty() ||
                        !script.iso_out.isEmpty());
    auto opened = [&window, script, started] {
      window.go_to_section(script.first);
      window.paint_section_now();
      if (window.images_drawn() > 0) std::fprintf(stderr, "Section images drawn: %d\n", window.images_drawn());
      const double first_paint_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      auto write_text = [](const QString& path, const std::string& text) {
        std::FILE* f = std::fopen(qPrintable(path), "w");
        if (!f) return std::fprintf(stderr, "cannot write %s\n", qPrintable(path)), void();
        const bool written = std::fwrite(text.data(), 1, text.size(), f) == text.size();
        if (std::fclose(f) != 0 || !written) std::fprintf(stderr, "cannot write %s (disk full?)\n", qPrintable(path));
      };
      auto finish_view = [&window, script, write_text, first_paint_s] {
        if (!script.measure_out.isEmpty()) {
          const std::string figures = window.measure_ui(first_paint_s);
          write_text(script.measure_out, figures);
          std::fprintf(stderr, "%s", figures.c_str());
        }
        if (!script.log_out.isEmpty()) write_text(script.log_out, window.log_text().toStdString() + "\n");
        if (!script.chosen.isEmpty()) window.select_object(script.chosen);
        if (!script.click.isEmpty()) {
          const QStringList xy = script.click.split(',');
          window.click_section(xy.value(0).toDouble(), xy.value(1).toDouble());
        }
        const int colon = script.picked.lastIndexOf(':');
        if (colon > 0) window.pick_surface(script.picked.left(colon), 0, script.picked.mid(colon + 1).toLong());
        if (!script.csv_path.isEmpty()) write_text(script.csv_path, window.measurements_csv());
        if (!script.quality_path.isEmpty()) write_text(script.quality_path, window.quality_csv());
        QPointer<QDialog> quality = script.quality_shot.isEmpty() ? nullptr : window.show_quality();
        QPointer<QDialog> report = script.remesh_shot.isEmpty() ? nullptr : window.show_remesh_report();
        if (!script.shot.isEmpty())
          QTimer::singleShot(800, &window, [&window, shot = script.shot, quality, report, script] {
            if (quality) {
              const bool saved = quality->grab().save(script.quality_shot);
              std::fprintf(stderr, saved ? "saved %s\n" : "cannot save %s\n", qPrintable(script.quality_shot));
            }
            if (report) {
              const bool saved = report->grab().save(script.remesh_shot);
              std::fprintf(stderr, saved ? "saved %s\n" : "cannot save %s\n", qPrintable(script.remesh_shot));
            }
            if (!script.view3d_shot.isEmpty()) {
              const bool saved = window.save_view3d_png(script.view3d_shot);
              std::fprintf(stderr, saved ? "saved %s\n" : "cannot save %s\n", qPrintable(script.view3d_shot));
            }
            const bool ok = window.grab().save(shot);
            std::fprintf(stderr, ok ? "saved %s\n" : "cannot save %s\n", qPrintable(shot));
            QApplication::exit(ok ? 0 : 1);
          });
      };
      auto finish = [&window, finish_view, script] {
        for (int k = 0; k < script.undo; ++k) {
          if (!window.document().can_undo()) {
            std::fprintf(stderr, "--undo: only %d step(s) to undo\n", k);
            QApplication::exit(1);
            return;
          }
          window.undo();
        }
        auto save_then_view = [&window, finish_view, script] {
          if (script.project_out.isEmpty()) return finish_view();
          window.save_project(script.project_out, finish_view);
        };
        if (script.patch.isEmpty()) return save_then_view();
        const QStringList parts = script.patch.split(':');
        const QStringList xyz = parts.value(1).split(',');
        const double radius = parts.value(2).toDouble();
        if (parts.size() != 3 || xyz.size() != 3 || !(radius > 0) ||
            !window.pick_patch(parts[0], um::Vec3{xyz[0].toDouble(), xyz[1].toDouble(), xyz[2].toDouble()}, radius,
                               save_then_view)) {
          std::fprintf(stderr, "--patch: give NAME:X,Y,Z:R of an object with a surface and a radius > 0\n");
          QApplication::exit(1);
        }
      };
      auto after_export = [&window, finish, script] {
        if (script.cab_dir.isEmpty()) return finish();
        window.reduce_to_cables([&window, finish, script] { window.export_cables(script.cab_dir, finish); });
      };
      auto after_simulation = [&window, after_export, script] {
        if (!script.exp_dir.isEmpty()) window.export_surfaces(script.exp_dir, script.exp_format, script.contact_distance, after_export);
        else after_export();
      };
      auto after_volume = [&window, after_simulation, script] {
        if (script.tet_dir.isEmpty()) return after_simulation();
        um::ops::TetOptions options;
        options.radius_edge = script.radius_edge;
        window.tetrahedralize(script.tet_dir, !script.ecs_box.isEmpty(), options, after_simulation);
      };
      // Volume steps: compute or open, then the isovalue, rendering and files.
      auto after_gvd = [&window, after_volume, script] {
        auto volume_steps = [&window, after_volume, script] {
          if (!script.isovalue.isEmpty()) window.set_isovalue(script.isovalue.toDouble());
          if (script.volume_render) window.set_volume_rendering(true);
          if (script.no_isosurface) window.show_isosurface(false);
          if (script.branch >= 0 && !window.select_branch(static_cast<std::uint32_t>(script.branch))) {
            std::fprintf(stderr, "--branch %d: the contour tree has no such branch\n", script.branch);
            QApplication::exit(1);
            return;
          }
          if (!script.volume_out.isEmpty()) window.save_volume(script.volume_out);
          if (!script.iso_out.isEmpty()) return window.save_isosurface(script.iso_out, after_volume);
          after_volume();
        };
        if (script.sdf_spacing > 0) return window.compute_sdf(script.sdf_spacing, volume_steps);
        if (!script.volume_in.isEmpty()) return window.open_volume(script.volume_in, volume_steps);
        after_volume();
      };
      auto after_ecs = [&window, after_gvd, script] {
        if (!script.ecs_path.isEmpty()) window.export_extracellular_space(script.ecs_path);
        if (script.gvd_depth <= 0) return after_gvd();
        window.compute_gvd(script.gvd_depth, [&window, after_gvd, script] {
          if (!script.gvd_path.isEmpty()) window.export_gvd(script.gvd_path);
          window.set_gvd_view(script.gvd_rings, script.gvd_explode);
          auto point = [](const QString& t) {
            const QStringList c = t.split(',');
            return c.size() == 3 ? um::Vec3{c[0].toDouble(), c[1].toDouble(), c[2].toDouble()} : um::Vec3{};
          };
          if (!script.gvd_route.isEmpty()) {
            const QStringList ends = script.gvd_route.split(':');
            if (ends.size() != 2 || !window.find_gvd_path(point(ends[0]), point(ends[1]))) {
              std::fprintf(stderr, "--gvd-path: no path (give X,Y,Z:X,Y,Z)\n");
              QApplication::exit(1);
              return;
            }
          }
          if (!script.gvd_pick.isEmpty()) {
            const QStringList ends = script.gvd_pick.split(':');
            if (ends.size() != 2 || !window.pick_gvd_path(point(ends[0]), point(ends[1]))) {
              std::fprintf(stderr, "--gvd-pick: the clicks found no path (give X,Y,Z:X,Y,Z of two points in view)\n");
              QApplication::exit(1);
              return;
            }
          }
          if (!script.aligned_path.isEmpty())
            return window.compute_aligned_cells([&window, after_gvd, script] {
              window.export_aligned_cells(script.aligned_path, after_gvd);
            });
          after_gvd();
        });
      };
      auto after_remesh = [&window, after_ecs, script, write_text] {
        if (!script.remesh_json.isEmpty()) {
          const std::string report = window.remesh_report_json();
          if (report.empty()) {
            std::fprintf(stderr, "--remesh-json: nothing was remeshed (give --remesh METHOD:N on a series with surfaces)\n");
            QApplication::exit(1);
            return;
          }
          write_text(script.remesh_json, report);
        }
        if (script.ecs_box.isEmpty()) return after_ecs();
        try {
          window.build_extracellular_space(um::ops::parse_ecs_box(script.ecs_box.toStdString()), after_ecs);
        } catch (const um::Error& e) {
          std::fprintf(stderr, "--ecs: %s\n", e.what());
          QApplication::exit(1);
        }
      };
      auto after_improvement = [&window, after_remesh, script] {
        const int colon = script.remesh_text.indexOf(':');
        if (colon <= 0) return after_remesh();
        try {
          um::RemeshOptions options;
          options.method = um::parse_remesh_method(script.remesh_text.left(colon).toStdString());
          options.samples = script.remesh_text.mid(colon + 1).toULong();
          window.remesh_surfaces(options, after_remesh);
        } catch (const um::Error& e) {
          std::fprintf(stderr, "--remesh: %s\n", e.what());
          QApplication::exit(1);
        }
      };
      auto after_reconstruction = [&window, after_improvement, script] {
        const int colon = script.improve_text.indexOf(':');
        if (colon > 0)
          window.improve_surfaces(script.improve_text.mid(colon + 1).toDouble(), script.improve_text.left(colon).toDouble(),
                                  after_improvement);
        else after_improvement();
      };
      auto after_section_gvd = [&window, finish, after_reconstruction, script] {
        if (script.forest_delta > 0) window.reconstruct_forest(script.forest_delta, after_reconstruction, script.forest_blocks);
        else if (script.rec) window.reconstruct_surfaces(after_reconstruction);
        else after_reconstruction();  // surfaces opened from a mesh file, or none (each step then says so)
      };
      auto after_curation = [&window, after_section_gvd, script] {
        if (script.section_gvd_depth <= 0) return after_section_gvd();
        window.compute_section_gvd(script.section_gvd_depth, [&window, after_section_gvd, script] {
          if (script.section_gvd_path.isEmpty()) return after_section_gvd();
          window.export_section_gvd(script.section_gvd_path, after_section_gvd);
        });
      };
      if (script.curate_delta > 0) window.curate_contours(script.curate_delta, after_curation);
      else after_curation();
    };
    if (!recover) {
      window.open_path(args.front(), opened);
    } else if (!window.recover_autosave({}, opened)) {
      std::fprintf(stderr, "--recover: no autosaved work waits to be recovered\n");
      return 1;
    }
  } else if (!shot.isEmpty()) {
    std::fprintf(stderr, "--screenshot needs a series to open\n");
    return 2;
  }
  if (!window.scripted()) QTimer::singleShot(0, &window, [&window] { window.offer_recovery(); });
  return app.exec();
}
