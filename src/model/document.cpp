#include "model/document.h"

namespace um {

Document::Document() : current_(std::make_shared<DocumentState>()) {
  auto s = std::make_shared<DocumentState>();
  s->series = std::make_shared<Series>();
  current_ = s;
}

void Document::reset(Series series, std::vector<Object> surfaces) {
  auto s = std::make_shared<DocumentState>();
  auto shared_series = std::make_shared<const Series>(std::move(series));
  ObjectId last = 0;
  for (Object& o : collect_objects(*shared_series)) {
    last = std::max(last, o.id);
    s->objects.emplace(o.id, std::make_shared<const Object>(std::move(o)));
  }
  for (Object& o : surfaces) {
    o.id = ++last;
    s->objects.emplace(o.id, std::make_shared<const Object>(std::move(o)));
  }
  s->series = std::move(shared_series);
  current_ = std::move(s);
  undo_.clear();
  redo_.clear();
  notify(kChangeAll);
}

void Document::load(Series series, std::vector<Object> objects) {
  auto s = std::make_shared<DocumentState>();
  s->series = std::make_shared<const Series>(std::move(series));
  for (Object& o : objects) {
    const ObjectId id = o.id;
    s->objects.emplace(id, std::make_shared<const Object>(std::move(o)));
  }
  current_ = std::move(s);
  undo_.clear();
  redo_.clear();
  notify(kChangeAll);
}

void Document::commit(DocumentState next, std::uint32_t mask, const std::string& description) {
  if (!next.series) next.series = current_->series;
  undo_.push_back({current_, mask, description});
  redo_.clear();
  current_ = std::make_shared<const DocumentState>(std::move(next));
  notify(mask);
}

void Document::undo() {
  if (undo_.empty()) return;
  Step step = std::move(undo_.back());
  undo_.pop_back();
  redo_.push_back({current_, step.mask, step.description});
  current_ = step.state;
  notify(step.mask);
}

void Document::redo() {
  if (redo_.empty()) return;
  Step step = std::move(redo_.back());
  redo_.pop_back();
  undo_.push_back({current_, step.mask, step.description});
  current_ = step.state;
  notify(step.mask);
}

void Document::notify(std::uint32_t mask) {
  for (auto& l : listeners_) l(mask);
}

}  // namespace um
