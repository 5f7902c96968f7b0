#pragma once
// Shared helpers for the tests: where the shared real data is, and a skip when it is absent.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/progress.h"

namespace um::test {

inline std::filesystem::path shared_data() { return ULTRAMESH_SHARED_DATA; }
inline std::filesystem::path shared_docs() { return ULTRAMESH_SHARED_DOCS; }
inline std::filesystem::path source_dir() { return ULTRAMESH_SOURCE_DIR; }

/// A fresh empty folder under the system temp dir, unique per test.
inline std::filesystem::path temp_dir(const std::string& tag) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  auto dir = std::filesystem::temp_directory_path() /
             ("ultramesh_test_" + std::string(info->test_suite_name()) + "_" + info->name() + "_" + tag);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// A Progress that cancels once the operation has come this far (overall fraction).
class CancelAt : public Progress {
 public:
  explicit CancelAt(double at) : at_(at) {}
  void report(const std::string&, double overall) override {
    if (overall >= at_) cancel();
  }

 private:
  double at_;
};

}  // namespace um::test

/// Skips the current test with a message when a shared data path does not exist.
#define UM_REQUIRE_PATH(p)                                                            \
  do {                                                                                \
    if (!std::filesystem::exists(p))                                                  \
      GTEST_SKIP() << "shared data not found at " << (p).string()                     \
                   << " (set ULTRAMESH_SHARED_DATA); skipping";                       \
  } while (0)
