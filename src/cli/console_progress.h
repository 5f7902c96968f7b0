#pragma once
// A progress line on stderr: "stage ... 42%". Quiet when asked or when stderr is not a tty.
// Ctrl-C cancels the running operation through Progress::cancel().
#include "core/progress.h"

namespace um::cli {

class ConsoleProgress : public Progress {
 public:
  explicit ConsoleProgress(bool quiet);
  ~ConsoleProgress() override;
  /// Installs a SIGINT handler that cancels this progress (one instance at a time).
  void cancel_on_interrupt();

 protected:
  void report(const std::string& stage, double overall) override;

 private:
  bool enabled_;
  bool drew_ = false;
};

}  // namespace um::cli
