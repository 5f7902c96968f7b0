#include "core/progress.h"

#include <algorithm>

namespace um {

void Progress::set_total_weight(double total) {
  std::lock_guard<std::mutex> lock(mutex_);
  total_weight_ = total > 0 ? total : 1.0;
}

void Progress::begin_stage(const std::string& name, double weight) {
  std::string stage;
  double value;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    done_weight_ += stage_weight_;
    stage_weight_ = std::max(0.0, weight);
    stage_fraction_ = 0.0;
    stage_ = name;
    stage = stage_;
    value = std::min(1.0, done_weight_ / total_weight_);
    last_reported_ = value;
  }
  report(stage, value);
}

void Progress::advance(double fraction) {
  std::string stage;
  double value;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stage_fraction_ = std::clamp(fraction, 0.0, 1.0);
    value = std::min(1.0, (done_weight_ + stage_weight_ * stage_fraction_) / total_weight_);
    if (value - last_reported_ < 0.001 && value < 1.0) return;
    last_reported_ = value;
    stage = stage_;
  }
  report(stage, value);
}

double Progress::overall() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::min(1.0, (done_weight_ + stage_weight_ * stage_fraction_) / total_weight_);
}

}  // namespace um
