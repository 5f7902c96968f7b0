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
  parser.addOption(reconstruct);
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
    window.open_path(args.front(), [&window, first, shot, rec] {
      window.go_to_section(first);
      auto finish = [&window, shot] {
        if (!shot.isEmpty())
          QTimer::singleShot(800, &window, [&window, shot] {
            const bool ok = window.grab().save(shot);
            std::fprintf(stderr, ok ? "saved %s\n" : "cannot save %s\n", qPrintable(shot));
            QApplication::exit(ok ? 0 : 1);
          });
      };
      if (rec) window.reconstruct_surfaces(finish);
      else finish();
    });
  } else if (!shot.isEmpty()) {
    std::fprintf(stderr, "--screenshot needs a series to open\n");
    return 2;
  }
  return app.exec();
}
