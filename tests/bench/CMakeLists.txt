# Benchmarks are programs, not tests: run them by hand and copy their output to
# docs/performance.md (see that file for the commands).
add_executable(bench_open bench_open.cpp)
target_link_libraries(bench_open PRIVATE um_io)
target_compile_definitions(bench_open PRIVATE ULTRAMESH_SHARED_DATA="${ULTRAMESH_SHARED_DATA}")

add_executable(bench_labels bench_labels.cpp)
target_link_libraries(bench_labels PRIVATE um_io ZLIB::ZLIB)
target_compile_definitions(bench_labels PRIVATE ULTRAMESH_SHARED_DATA="${ULTRAMESH_SHARED_DATA}"
                                               ULTRAMESH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Needs VTK (the marching-cubes baseline); built when the app is.
if(ULTRAMESH_BUILD_UI)
  find_package(VTK 9.1 REQUIRED COMPONENTS FiltersGeneral CommonDataModel CommonCore)
  add_executable(bench_tiling bench_tiling.cpp)
  target_link_libraries(bench_tiling PRIVATE um_io um_algo ${VTK_LIBRARIES})
  target_compile_definitions(bench_tiling PRIVATE ULTRAMESH_SHARED_DATA="${ULTRAMESH_SHARED_DATA}")
endif()

if(ULTRAMESH_BUILD_UI)
  add_executable(bench_forest bench_forest.cpp)
  target_link_libraries(bench_forest PRIVATE um_ops um_io um_algo ${VTK_LIBRARIES})
  target_compile_definitions(bench_forest PRIVATE ULTRAMESH_SHARED_DATA="${ULTRAMESH_SHARED_DATA}")
endif()

add_executable(bench_cable bench_cable.cpp)
target_link_libraries(bench_cable PRIVATE um_ops um_io um_algo)
target_compile_definitions(bench_cable PRIVATE ULTRAMESH_SHARED_DATA="${ULTRAMESH_SHARED_DATA}")

add_executable(bench_improve bench_improve.cpp)
target_link_libraries(bench_improve PRIVATE um_io um_algo)

add_executable(bench_remesh bench_remesh.cpp)
target_link_libraries(bench_remesh PRIVATE um_io um_algo)

add_executable(bench_aligned_cells bench_aligned_cells.cpp)
target_link_libraries(bench_aligned_cells PRIVATE um_ops um_io um_algo)
target_compile_definitions(bench_aligned_cells PRIVATE ULTRAMESH_SHARED_DATA="${ULTRAMESH_SHARED_DATA}"
                                                       ULTRAMESH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(bench_gvd bench_gvd.cpp)
target_link_libraries(bench_gvd PRIVATE um_ops um_io um_algo)
target_compile_definitions(bench_gvd PRIVATE ULTRAMESH_SHARED_DATA="${ULTRAMESH_SHARED_DATA}"
                                             ULTRAMESH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# Needs VTK (vtkImplicitPolyDataDistance, vtkFlyingEdges3D, vtkContourFilter as baselines).
if(ULTRAMESH_BUILD_UI)
  find_package(VTK 9.1 REQUIRED COMPONENTS FiltersCore CommonDataModel CommonCore)
  add_executable(bench_volume bench_volume.cpp)
  target_link_libraries(bench_volume PRIVATE um_ops um_io um_algo ${VTK_LIBRARIES})
endif()

add_executable(bench_project bench_project.cpp)
target_link_libraries(bench_project PRIVATE um_ops um_io um_algo)
target_compile_definitions(bench_project PRIVATE ULTRAMESH_SHARED_DATA="${ULTRAMESH_SHARED_DATA}")

add_executable(bench_scaling bench_scaling.cpp)
target_link_libraries(bench_scaling PRIVATE um_io um_algo)
