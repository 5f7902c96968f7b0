#pragma once
// MPI for `reconstruct --mpi`, fenced in the application: only mpi_session.cpp includes mpi.h,
// and the engine sees a rank, a number of ranks and a barrier (ops::BlockOptions).
#include <memory>

namespace um::cli {

class MpiSession {
 public:
  /// MPI_Init. Throws InvalidInput when this build has no MPI (Open MPI: libopenmpi-dev).
  MpiSession(int& argc, char**& argv);
  ~MpiSession();  ///< MPI_Finalize
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  void barrier();
  /// Ends every rank (one rank's error must not leave the others waiting at a barrier).
  [[noreturn]] void abort(int code);
  static bool available();

 private:
  int rank_ = 0, size_ = 1;
};

}  // namespace um::cli
