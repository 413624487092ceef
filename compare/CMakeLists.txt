# clothcmp_compare: running solvers on scenes and writing run outputs; clothcmp: the CLI.
# The sources compile once (they see no Bullet header) and link twice: with bullet_ref, and
# for build/clothcmp-float with bullet_ref_float.
add_library(clothcmp_compare_objects OBJECT
  solvers.cpp
  run.cpp
  progress.cpp
  compare.cpp
  resources.cpp
  refinement.cpp
  matched.cpp
  warnings.cpp
  figures.cpp
  render.cpp
  font.cpp
  report.cpp
  pictures.cpp
  program.cpp
  forensics_picture.cpp
  sweep.cpp
  parallel.cpp
  stability_suite.cpp
  work_precision_plot.cpp
  max_step.cpp
  max_step_plot.cpp
  image_diff.cpp
  baseline.cpp
  regress.cpp
)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)
pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)
find_package(OpenSSL REQUIRED)  # SHA-256 of a baseline's final states
set(compare_dependencies clothcmp_core mycloth Threads::Threads PkgConfig::OSMESA
  PkgConfig::FREETYPE PkgConfig::LIBPNG OpenSSL::Crypto)
target_link_libraries(clothcmp_compare_objects PUBLIC ${compare_dependencies})
clothcmp_precompile(clothcmp_compare_objects)
# What a baseline's provenance records of the build: the flags that change results.
string(TOUPPER "${CMAKE_BUILD_TYPE}" build_type)
set_property(SOURCE baseline.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  "CLOTHCMP_BUILD_FLAGS=\"${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${build_type}}, native kernels ${CLOTHCMP_NATIVE}\"")

# The command line: one file per command, one shared preamble (compare/cli/command.h).
add_library(clothcmp_cli_objects OBJECT
  cli/main.cpp
  cli/command.cpp
  cli/picture_flags.cpp
  cli/run_command.cpp
  cli/compare_command.cpp
  cli/render_command.cpp
  cli/solvers_command.cpp
  cli/sweep_command.cpp
  cli/stability_command.cpp
  cli/regress_command.cpp
)
target_link_libraries(clothcmp_cli_objects PUBLIC ${compare_dependencies} CLI11::CLI11)
clothcmp_precompile(clothcmp_cli_objects <CLI/CLI.hpp>)

# clothcmp_compare (with bullet_ref) and build/clothcmp, where the README says it is; the
# same for single-precision Bullet when the twin is built.
function(clothcmp_variant library bullet executable)
  add_library(${library} STATIC $<TARGET_OBJECTS:clothcmp_compare_objects>)
  target_link_libraries(${library} PUBLIC ${compare_dependencies} ${bullet})
  add_executable(${executable} $<TARGET_OBJECTS:clothcmp_cli_objects>)
  target_link_libraries(${executable} PRIVATE ${library} CLI11::CLI11)
  set_target_properties(${executable} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endfunction()
clothcmp_variant(clothcmp_compare bullet_ref clothcmp)
if(TARGET bullet_ref_float)
  clothcmp_variant(clothcmp_compare_float bullet_ref_float clothcmp-float)
endif()
