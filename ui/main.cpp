// ultramesh: the desktop application.
#include <QApplication>
#include <QCommandLineParser>
#include <QSurfaceFormat>
#include <QTimer>
#include <QVTKOpenGLNativeWidget.h>
#include <cstdio>

#include "main_window.h"

int main(int argc, char** argv) {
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
  parser.addPositionalArgument("series", "Series to open (.ser, .jser, TrakEM2 .xml, label volume)");
  QCommandLineOption screenshot("screenshot", "Open the series, go to section N (see --section), save a PNG of the window and quit.", "png");
  QCommandLineOption section("section", "Section position to show first (0-based).", "n", "0");
  QCommandLineOption reconstruct("reconstruct", "Reconstruct the surfaces after opening.");
  QCommandLineOption curate_opt("curate", "Curate the contours after opening (before --reconstruct): every pair of objects at least D apart on each section.", "D");
  parser.addOption(curate_opt);
  QCommandLineOption forest_opt("forest", "Reconstruct all objects together as a forest with gap D after opening (curate, tile, separate, certify), instead of --reconstruct.", "D");
  parser.addOption(forest_opt);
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
  parser.addOption(export_dir);
  parser.addOption(export_format);
  parser.addOption(contact);
  parser.addOption(screenshot);
  parser.addOption(section);
  parser.process(app);

  um::ui::MainWindow window;
  window.show();
  const QStringList args = parser.positionalArguments();
  const int first = parser.value(section).toInt();
  const QString shot = parser.value(screenshot);
  if (!args.isEmpty()) {
    const bool rec = parser.isSet(reconstruct);
    const double curate_delta = parser.isSet(curate_opt) ? parser.value(curate_opt).toDouble() : 0.0;
    const double forest_delta = parser.isSet(forest_opt) ? parser.value(forest_opt).toDouble() : 0.0;
    const QString chosen = parser.value(select);
    const QString csv_path = parser.value(csv);
    const QString exp_dir = parser.value(export_dir), exp_format = parser.value(export_format);
    const QString cab_dir = parser.value(cable_dir);
    const QString picked = parser.value(pick);
    const QString improve_text = parser.value(improve_opt);
    const double contact_distance = parser.value(contact).toDouble();
    window.open_path(args.front(), [&window, first, shot, rec, chosen, csv_path, curate_delta, forest_delta, exp_dir,
                                    exp_format, contact_distance, cab_dir, picked, improve_text] {
      window.go_to_section(first);
      auto finish = [&window, shot, chosen, csv_path, picked] {
        if (!chosen.isEmpty()) window.select_object(chosen);
        const int colon = picked.lastIndexOf(':');
        if (colon > 0) window.pick_surface(picked.left(colon), 0, picked.mid(colon + 1).toLong());
        if (!csv_path.isEmpty()) {
          std::FILE* f = std::fopen(qPrintable(csv_path), "w");
          if (f) {
            const std::string text = window.measurements_csv();
            std::fwrite(text.data(), 1, text.size(), f);
            std::fclose(f);
          }
        }
        if (!shot.isEmpty())
          QTimer::singleShot(800, &window, [&window, shot] {
            const bool ok = window.grab().save(shot);
            std::fprintf(stderr, ok ? "saved %s\n" : "cannot save %s\n", qPrintable(shot));
            QApplication::exit(ok ? 0 : 1);
          });
      };
      auto after_export = [&window, finish, cab_dir] {
        if (cab_dir.isEmpty()) return finish();
        window.reduce_to_cables([&window, finish, cab_dir] { window.export_cables(cab_dir, finish); });
      };
      auto after_improvement = [&window, after_export, exp_dir, exp_format, contact_distance] {
        if (!exp_dir.isEmpty()) window.export_surfaces(exp_dir, exp_format, contact_distance, after_export);
        else after_export();
      };
      auto after_reconstruction = [&window, after_improvement, improve_text] {
        const int colon = improve_text.indexOf(':');
        if (colon > 0) window.improve_surfaces(improve_text.mid(colon + 1).toDouble(), improve_text.left(colon).toDouble(), after_improvement);
        else after_improvement();
      };
      auto after_curation = [&window, rec, forest_delta, finish, after_reconstruction] {
        if (forest_delta > 0) window.reconstruct_forest(forest_delta, after_reconstruction);
        else if (rec) window.reconstruct_surfaces(after_reconstruction);
        else finish();
      };
      if (curate_delta > 0) window.curate_contours(curate_delta, after_curation);
      else after_curation();
    });
  } else if (!shot.isEmpty()) {
    std::fprintf(stderr, "--screenshot needs a series to open\n");
    return 2;
  }
  return app.exec();
}
