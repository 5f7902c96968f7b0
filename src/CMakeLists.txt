# um_core: geometry types, errors, progress, transforms, the document model. No third-party
# dependency but the system's threads: everything above links it.
add_library(um_core STATIC
  core/color.cpp
  core/memory.cpp
  core/parallel.cpp
  core/progress.cpp
  core/transform.cpp
  model/series.cpp
  model/object.cpp
  model/surface_mesh.cpp
  model/mesh_pieces.cpp
  model/document.cpp
)
find_package(Threads REQUIRED)
target_include_directories(um_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(um_core PUBLIC Threads::Threads)

# um_io: readers and writers. XML, JSON, HDF5, TIFF and zlib stay PRIVATE.
add_library(um_io STATIC
  io/text_scan.cpp
  io/reconstruct_reader.cpp
  io/reconstruct_writer.cpp
  io/jser_reader.cpp
  io/trakem2_reader.cpp
  io/label_volume_reader.cpp
  io/label_polygons.cpp
  io/read_any.cpp
  io/mesh_io.cpp
  io/mdl_io.cpp
  io/cable_io.cpp
  io/volume_io.cpp
  io/image_stack.cpp
  io/project_io.cpp
)
target_link_libraries(um_io PUBLIC um_core
  PRIVATE pugixml::pugixml nlohmann_json::nlohmann_json ZLIB::ZLIB TIFF::TIFF PNG::PNG
          ${HDF5_C_LIBRARIES})
target_include_directories(um_io PRIVATE ${HDF5_C_INCLUDE_DIRS})

# um_algo: algorithms. CGAL goes only into the .cpp files of this library.
find_package(CGAL REQUIRED)
add_library(um_algo STATIC
  algo/phantom.cpp
  algo/verify.cpp
  algo/contour_reproduction.cpp
  algo/predicates.cpp
  algo/mesh_quality.cpp
  algo/forest_certificate.cpp
  algo/contour_validity.cpp
  algo/tiler.cpp
  algo/curation.cpp
  algo/forest_separation.cpp
  algo/contact_regions.cpp
  algo/cable.cpp
  algo/mesh_repair.cpp
  algo/mesh_improve.cpp
  algo/ecs.cpp
  algo/geodesic_patch.cpp
  algo/curvature.cpp
  algo/cvt.cpp
  algo/remesh.cpp
  algo/segmentation.cpp
  algo/gvd.cpp
  algo/sdf.cpp
  algo/isosurface.cpp
  algo/contour_tree.cpp
  algo/contour_spectrum.cpp
  algo/aligned_cells.cpp
)
# Clipper (libpolyclipping-dev): integer polygon Booleans and offsets for the 2-D curation.
find_library(POLYCLIPPING_LIBRARY polyclipping REQUIRED)
# Eigen (libeigen3-dev): the sparse solver of CGAL's mean curvature flow skeletonization.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
include(CGAL_Eigen3_support)
# liblbfgs (liblbfgs-dev): L-BFGS on the CVT energy, the optimiser of Liu et al. 2009.
find_library(LBFGS_LIBRARY lbfgs REQUIRED)
# voro++ (voro++-dev): the ordinary Voronoi cells, clipped to a box, of the aligned cells.
find_library(VORO_LIBRARY voro++ REQUIRED)
find_path(VORO_INCLUDE_DIR voro++/voro++.hh REQUIRED)
target_include_directories(um_algo PRIVATE ${VORO_INCLUDE_DIR})
target_link_libraries(um_algo PUBLIC um_core PRIVATE CGAL::CGAL CGAL::Eigen3_support ${POLYCLIPPING_LIBRARY} ${LBFGS_LIBRARY}
                      ${VORO_LIBRARY})

# um_ops: operations described once for the CLI and the GUI.
add_library(um_ops STATIC
  ops/info.cpp
  ops/reconstruct.cpp
  ops/blocks.cpp
  ops/curate.cpp
  ops/export.cpp
  ops/cable.cpp
  ops/gvd.cpp
  ops/mesh_ops.cpp
  ops/simulation_mesh.cpp
  ops/volume.cpp
  ops/aligned_cells.cpp
)
target_link_libraries(um_ops PUBLIC um_core um_algo um_io PRIVATE nlohmann_json::nlohmann_json)

add_executable(ultramesh-cli
  cli/main.cpp
  cli/console_progress.cpp
  cli/mpi_session.cpp
)
target_link_libraries(ultramesh-cli PRIVATE um_ops um_io um_algo CLI11::CLI11 nlohmann_json::nlohmann_json)
# MPI (Open MPI) only for `reconstruct --mpi`, only in the command-line program.
find_package(MPI COMPONENTS C)
if(MPI_C_FOUND)
  target_link_libraries(ultramesh-cli PRIVATE MPI::MPI_C)
  target_compile_definitions(ultramesh-cli PRIVATE UM_WITH_MPI=1)
else()
  message(STATUS "MPI not found: ultramesh-cli is built without --mpi (install libopenmpi-dev)")
endif()
