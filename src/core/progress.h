#pragma once
// Progress reporting and cooperative cancellation for long operations.
//
// An operation calls begin_stage() for each of its stages with a relative weight, advance()
// with the fraction of the current stage done, and throw_if_cancelled() in its loops. The
// base class is a thread-safe null implementation: cancel() may be called from any thread,
// and report() is only called when the overall fraction changes by at least 0.1 % or the
// stage changes (throttling lives here so that loops may call advance() freely).
#include <atomic>
#include <mutex>
#include <string>

#include "core/errors.h"

namespace um {

class Progress {
 public:
  virtual ~Progress() = default;

  /// Starts a stage. `weight` is its share of the whole run relative to the other stages
  /// declared with set_total_weight() (default total 1: a single stage of weight 1).
  void begin_stage(const std::string& name, double weight = 1.0);
  /// Fraction in [0, 1] of the current stage; values are clamped.
  void advance(double fraction);
  /// Declares the sum of the stage weights of the run (default 1).
  void set_total_weight(double total);

  void cancel() { cancelled_.store(true); }
  bool cancelled() const {
    return cancelled_.load(std::memory_order_relaxed) || (parent_ && parent_->cancelled());
  }
  /// Makes this progress report cancelled whenever `parent` is: for the inner steps of an
  /// operation whose stages are reported by the parent. `parent` must outlive this object.
  void follow_cancellation_of(const Progress* parent) { parent_ = parent; }
  void throw_if_cancelled() const {
    if (cancelled()) throw Cancelled();
  }
  /// Overall fraction done in [0, 1].
  double overall() const;

 protected:
  /// Called (throttled) with the stage name and the overall fraction. Override to display.
  virtual void report(const std::string& /*stage*/, double /*overall*/) {}

 private:
  std::atomic<bool> cancelled_{false};
  const Progress* parent_ = nullptr;
  mutable std::mutex mutex_;
  std::string stage_;
  double total_weight_ = 1.0;
  double done_weight_ = 0.0;   // weight of finished stages
  double stage_weight_ = 0.0;  // weight of the current stage
  double stage_fraction_ = 0.0;
  double last_reported_ = -1.0;
};

/// A Progress that does nothing but can still be cancelled.
using NullProgress = Progress;

/// The progress of a step that reports its own stages (a reader) run as one stage of a larger
/// operation: its overall fraction is the parent's current stage's fraction, and it is
/// cancelled with the parent. `parent` must outlive it.
class StageProgress : public Progress {
 public:
  explicit StageProgress(Progress& parent) : parent_stage_(parent) { follow_cancellation_of(&parent); }

 protected:
  void report(const std::string&, double overall) override { parent_stage_.advance(overall); }

 private:
  Progress& parent_stage_;
};

}  // namespace um
