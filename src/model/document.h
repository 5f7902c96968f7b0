#pragma once
// The document: an immutable Series plus objects, each held as shared_ptr<const ...> so that a
// version is a cheap set of pointers. An edit builds new versions of what it changes and
// commit()s them with a change mask; undo and redo swap whole states. Worker threads take a
// snapshot() and never touch the live document.
//
// Not thread-safe: the owner (the GUI thread, or the CLI) serialises calls.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "model/object.h"
#include "model/series.h"

namespace um {

enum ChangeMask : std::uint32_t {
  kChangeNone = 0,
  kChangeSeries = 1u << 0,    ///< sections or contours
  kChangeObjects = 1u << 1,   ///< object set, names, colours, visibility
  kChangeMeshes = 1u << 2,
  kChangeAll = 0xffffffffu,
};

/// One immutable version of everything.
struct DocumentState {
  std::shared_ptr<const Series> series;
  std::map<ObjectId, std::shared_ptr<const Object>> objects;
};

class Document {
 public:
  using Listener = std::function<void(std::uint32_t change_mask)>;

  Document();
  /// Replaces everything with a freshly loaded series; clears undo history. `surfaces`:
  /// objects without contours (surface meshes opened from a file), numbered after the
  /// series' objects.
  void reset(Series series, std::vector<Object> surfaces = {});
  /// Replaces everything with saved objects (a project read back), ids as they are (unique);
  /// clears undo history.
  void load(Series series, std::vector<Object> objects);

  const DocumentState& state() const { return *current_; }
  std::shared_ptr<const DocumentState> snapshot() const { return current_; }
  const Series& series() const { return *current_->series; }

  /// Commits a new state; `description` appears in the Edit menu ("Undo <description>").
  void commit(DocumentState next, std::uint32_t change_mask, const std::string& description);

  bool can_undo() const { return !undo_.empty(); }
  bool can_redo() const { return !redo_.empty(); }
  std::string undo_text() const { return undo_.empty() ? std::string() : undo_.back().description; }
  std::string redo_text() const { return redo_.empty() ? std::string() : redo_.back().description; }
  void undo();
  void redo();
  std::size_t history_size() const { return undo_.size(); }

  /// Called after every change with the mask of what changed.
  void add_listener(Listener l) { listeners_.push_back(std::move(l)); }

 private:
  struct Step {
    std::shared_ptr<const DocumentState> state;  ///< the state to return to
    std::uint32_t mask;
    std::string description;
  };
  void notify(std::uint32_t mask);

  std::shared_ptr<const DocumentState> current_;
  std::vector<Step> undo_, redo_;
  std::vector<Listener> listeners_;
};

}  // namespace um
