find_package(GTest REQUIRED)

# One test runner; each file is a suite. Labels follow architecture.md.
add_executable(um_tests
  unit/test_main.cpp
  unit/test_core.cpp
  unit/test_document.cpp
  unit/test_reconstruct.cpp
  unit/test_jser.cpp
  unit/test_trakem2.cpp
  unit/test_label_volume.cpp
  unit/test_phantom.cpp
  unit/test_fuzz.cpp
  unit/test_mesh_io.cpp
  unit/test_mdl.cpp
  unit/test_verify.cpp
  unit/test_pieces.cpp
  unit/test_contour_validity.cpp
  unit/test_tiler.cpp
  unit/test_curation.cpp
  unit/test_separation.cpp
  unit/test_blocks.cpp
  unit/test_cable.cpp
  unit/test_repair.cpp
  unit/test_improve.cpp
  unit/test_ecs.cpp
  unit/test_remesh.cpp
  unit/test_gvd.cpp
  unit/test_volume.cpp
  unit/test_aligned_cells.cpp
  unit/test_project.cpp
  unit/test_geodesic_patch.cpp
)
target_link_libraries(um_tests PRIVATE um_ops um_io um_algo GTest::gtest PNG::PNG)
target_include_directories(um_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/unit)
target_compile_definitions(um_tests PRIVATE
  ULTRAMESH_SHARED_DATA="${ULTRAMESH_SHARED_DATA}"
  ULTRAMESH_SHARED_DOCS="${ULTRAMESH_SHARED_DOCS}"
  ULTRAMESH_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

include(GoogleTest)
gtest_discover_tests(um_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit TIMEOUT 300)

add_subdirectory(cli)
add_subdirectory(bench)

# Widget tests: QTest on the offscreen platform (no display needed).
if(ULTRAMESH_BUILD_UI)
  find_package(Qt5 5.15 REQUIRED COMPONENTS Test)
  add_executable(um_ui_tests ui/test_section_view.cpp)
  set_target_properties(um_ui_tests PROPERTIES AUTOMOC ON)
  target_link_libraries(um_ui_tests PRIVATE um_ui Qt5::Test)
  add_test(NAME ui.section_view COMMAND um_ui_tests)
  set_tests_properties(ui.section_view PROPERTIES LABELS gui ENVIRONMENT "QT_QPA_PLATFORM=offscreen" TIMEOUT 120)
endif()
