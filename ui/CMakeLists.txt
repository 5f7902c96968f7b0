set(CMAKE_AUTOMOC ON)
set(CMAKE_AUTORCC ON)
find_package(Qt5 5.15 REQUIRED COMPONENTS Widgets Concurrent)
find_package(VTK 9.1 REQUIRED COMPONENTS GUISupportQt RenderingOpenGL2 RenderingCore
             InteractionStyle InteractionWidgets CommonCore CommonDataModel FiltersSources
             RenderingFreeType RenderingVolume RenderingVolumeOpenGL2 IOImage)

add_library(um_ui STATIC
  main_window.cpp
  section_view.cpp
  view3d.cpp
  task_runner.cpp
  volume_panel.cpp
  contour_tree_view.cpp
  ${PROJECT_SOURCE_DIR}/resources/resources.qrc
)
target_include_directories(um_ui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(um_ui PUBLIC um_ops um_io um_algo Qt5::Widgets Qt5::Concurrent ${VTK_LIBRARIES})
vtk_module_autoinit(TARGETS um_ui MODULES ${VTK_LIBRARIES})

add_executable(ultramesh main.cpp)
target_link_libraries(ultramesh PRIVATE um_ui)
vtk_module_autoinit(TARGETS ultramesh MODULES ${VTK_LIBRARIES})
