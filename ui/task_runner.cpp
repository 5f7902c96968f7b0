#include "task_runner.h"

#include <QApplication>
#include <QFutureWatcher>
#include <QProgressDialog>
#include <QtConcurrent>

#include "core/errors.h"

namespace um::ui {

TaskRunner::TaskRunner(QWidget* parent) : QObject(parent), parent_(parent) {}

void TaskRunner::run(const QString& title, std::function<void(um::Progress&)> work,
                     std::function<void(const QString&)> done) {
  if (busy_) return;
  busy_ = true;
  auto progress = std::make_shared<QtProgress>();
  auto* dialog = new QProgressDialog(title, tr("Cancel"), 0, 1000, parent_);
  dialog->setWindowModality(Qt::WindowModal);
  dialog->setMinimumDuration(300);
  dialog->setAutoClose(false);
  dialog->setAutoReset(false);
  dialog->setValue(0);
  connect(progress.get(), &QtProgress::changed, dialog, [dialog, title](QString stage, int permille) {
    dialog->setLabelText(title + "\n" + stage);
    dialog->setValue(permille);
  }, Qt::QueuedConnection);
  connect(dialog, &QProgressDialog::canceled, this, [progress] { progress->cancel(); });
  auto error = std::make_shared<QString>();
  auto* watcher = new QFutureWatcher<void>(this);
  connect(watcher, &QFutureWatcher<void>::finished, this, [this, watcher, dialog, error, done] {
    dialog->hide();
    dialog->deleteLater();
    watcher->deleteLater();
    busy_ = false;
    done(*error);
  });
  watcher->setFuture(QtConcurrent::run([work, progress, error] {
    try {
      work(*progress);
    } catch (const um::Cancelled&) {
      *error = QStringLiteral("cancelled");
    } catch (const std::exception& e) {
      *error = QString::fromStdString(e.what());
    }
  }));
}

}  // namespace um::ui
