#pragma once
// Runs an engine operation on a worker thread with a progress bar and a Cancel button.
// The operation receives a um::Progress; Cancel calls Progress::cancel() and the operation
// throws um::Cancelled at its next check, leaving the document untouched.
#include <QObject>
#include <QString>
#include <functional>
#include <memory>

#include "core/progress.h"

class QProgressDialog;
class QWidget;

namespace um::ui {

class QtProgress : public QObject, public um::Progress {
  Q_OBJECT
 signals:
  void changed(QString stage, int permille);

 protected:
  void report(const std::string& stage, double overall) override {
    emit changed(QString::fromStdString(stage), static_cast<int>(overall * 1000));
  }
};

class TaskRunner : public QObject {
  Q_OBJECT
 public:
  explicit TaskRunner(QWidget* parent);
  /// Runs `work` on a worker thread; `done` runs on the GUI thread with an empty error on
  /// success, "cancelled" when cancelled, or the error message.
  void run(const QString& title, std::function<void(um::Progress&)> work,
           std::function<void(const QString& error)> done);
  bool busy() const { return busy_; }

 private:
  QWidget* parent_;
  bool busy_ = false;
};

}  // namespace um::ui
