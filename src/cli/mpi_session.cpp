#include "cli/mpi_session.h"

#include <cstdlib>

#include "core/errors.h"

#ifdef UM_WITH_MPI
// The C API only: Open MPI's deprecated C++ bindings need a library we do not link.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace um::cli {

#ifdef UM_WITH_MPI
MpiSession::MpiSession(int& argc, char**& argv) {
  MPI_Init(&argc, &argv);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}
MpiSession::~MpiSession() { MPI_Finalize(); }
void MpiSession::barrier() { MPI_Barrier(MPI_COMM_WORLD); }
void MpiSession::abort(int code) {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}
bool MpiSession::available() { return true; }
#else
MpiSession::MpiSession(int&, char**&) {
  throw InvalidInput("", 0, "--mpi: this build of ultramesh-cli has no MPI",
                     "install libopenmpi-dev (scripts/setup-debian.sh does) and rebuild");
}
MpiSession::~MpiSession() = default;
void MpiSession::barrier() {}
void MpiSession::abort(int code) { std::exit(code); }
bool MpiSession::available() { return false; }
#endif

}  // namespace um::cli
