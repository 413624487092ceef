# clothcmp_core: scene definition and loading, the shared Model, the Solver interface,
# energies and run files. No solver and no Bullet header here.
add_library(clothcmp_core STATIC
  bounded_file.cpp
  file_set.cpp
  json_input.cpp
  scene.cpp
  scene_sections.cpp
  model.cpp
  energy.cpp
  metrics.cpp
  shape_figures.cpp
  stability.cpp
  run_files.cpp
  frame_store.cpp
  timing.cpp
  run_spec.cpp
  text.cpp
  step_bound.cpp
  initial_contact.cpp
  tube.cpp
  baseline_states.cpp
  figure_table.cpp
)
target_include_directories(clothcmp_core PUBLIC ${PROJECT_SOURCE_DIR})
find_package(ZLIB REQUIRED)
target_link_libraries(clothcmp_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json ZLIB::ZLIB)
# The distances between clouds (Chamfer, Hausdorff): numerical, and reads no input.
set_property(SOURCE metrics.cpp APPEND PROPERTY COMPILE_OPTIONS ${kernel_cxx_flags})
