#pragma once
// The error hierarchy of the engine. Every message names what was wrong (file, line, object)
// and, where there is one, what the user can do about it. Callers catch um::Error.
#include <stdexcept>
#include <string>

namespace um {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The input is malformed or unsupported. `file` and `line` (1-based, 0 = unknown) locate it.
class InvalidInput : public Error {
 public:
  InvalidInput(const std::string& file, int line, const std::string& what_is_wrong,
               const std::string& what_to_do = {})
      : Error(format(file, line, what_is_wrong, what_to_do)), file_(file), line_(line) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }

  static std::string format(const std::string& file, int line, const std::string& what,
                            const std::string& todo) {
    std::string m = file;
    if (line > 0) m += ":" + std::to_string(line);
    if (!m.empty()) m += ": ";
    m += what;
    if (!todo.empty()) m += " (" + todo + ")";
    return m;
  }

 private:
  std::string file_;
  int line_ = 0;
};

/// A file could not be opened, read or written.
class IoError : public Error {
 public:
  using Error::Error;
};

/// A geometric or topological precondition failed (non-manifold mesh, etc.).
class TopologyError : public Error {
 public:
  using Error::Error;
};

/// Thrown by Progress::throw_if_cancelled(); the operation leaves its inputs untouched.
class Cancelled : public Error {
 public:
  Cancelled() : Error("cancelled by the user") {}
};

}  // namespace um
