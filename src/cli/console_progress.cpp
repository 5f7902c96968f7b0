#include "cli/console_progress.h"

#include <unistd.h>

#include <csignal>
#include <cstdio>

namespace um::cli {

namespace {
ConsoleProgress* g_interruptible = nullptr;
extern "C" void on_sigint(int) {
  if (g_interruptible) g_interruptible->cancel();
}
}  // namespace

ConsoleProgress::ConsoleProgress(bool quiet) : enabled_(!quiet && isatty(STDERR_FILENO)) {}

ConsoleProgress::~ConsoleProgress() {
  if (g_interruptible == this) g_interruptible = nullptr;
  if (drew_) std::fputc('\n', stderr);
}

void ConsoleProgress::cancel_on_interrupt() {
  g_interruptible = this;
  std::signal(SIGINT, on_sigint);
}

void ConsoleProgress::report(const std::string& stage, double overall) {
  if (!enabled_) return;
  std::fprintf(stderr, "\r%-50.50s %3d%%", stage.c_str(), static_cast<int>(overall * 100 + 0.5));
  std::fflush(stderr);
  drew_ = true;
}

}  // namespace um::cli
