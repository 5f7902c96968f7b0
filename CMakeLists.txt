cmake_minimum_required(VERSION 3.20)
# VTK's Debian CMake package needs the C language enabled (MPI::MPI_C).
project(ultramesh VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  # CGAL in Debug is many times slower; RelWithDebInfo keeps asserts off and symbols on.
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

option(ULTRAMESH_BUILD_UI "Build the Qt application" ON)
option(ULTRAMESH_BUILD_TESTS "Build the tests" ON)
set(ULTRAMESH_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder of the shared real data sets; tests that need it are skipped when it is absent")
set(ULTRAMESH_SHARED_DOCS "${PROJECT_SOURCE_DIR}/../shared/docs" CACHE PATH
    "Folder of the shared format examples")

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(Threads REQUIRED)
find_package(pugixml REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(TIFF REQUIRED)
find_package(PNG REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)

add_subdirectory(src)
if(ULTRAMESH_BUILD_UI)
  add_subdirectory(ui)
endif()
if(ULTRAMESH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
