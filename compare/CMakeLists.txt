# clothcmp_compare: running solvers on scenes and writing run outputs; clothcmp: the CLI.
add_library(clothcmp_compare STATIC
  solvers.cpp
  run.cpp
  progress.cpp
  compare.cpp
  refinement.cpp
  matched.cpp
  warnings.cpp
  figures.cpp
  render.cpp
  font.cpp
  report.cpp
  pictures.cpp
  forensics_picture.cpp
  sweep.cpp
  parallel.cpp
  stability_suite.cpp
  work_precision_plot.cpp
  max_step.cpp
  max_step_plot.cpp
)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)
pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)
target_link_libraries(clothcmp_compare PUBLIC clothcmp_core mycloth bullet_ref Threads::Threads
  PkgConfig::OSMESA PkgConfig::FREETYPE PkgConfig::LIBPNG)

# The command line: one file per command, one shared preamble (compare/cli/command.h).
add_executable(clothcmp
  cli/main.cpp
  cli/command.cpp
  cli/picture_flags.cpp
  cli/run_command.cpp
  cli/compare_command.cpp
  cli/render_command.cpp
  cli/solvers_command.cpp
  cli/sweep_command.cpp
  cli/stability_command.cpp
)
target_link_libraries(clothcmp PRIVATE clothcmp_compare CLI11::CLI11)
# build/clothcmp, where the README says it is.
set_target_properties(clothcmp PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
