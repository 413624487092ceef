# clothcmp_compare: running solvers on scenes and writing run outputs; clothcmp: the CLI.
add_library(clothcmp_compare STATIC
  solvers.cpp
  run.cpp
  progress.cpp
  compare.cpp
  render.cpp
  report.cpp
  pictures.cpp
)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)
pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)
target_link_libraries(clothcmp_compare PUBLIC clothcmp_core mycloth bullet_ref Threads::Threads
  PkgConfig::OSMESA PkgConfig::FREETYPE PkgConfig::LIBPNG)

add_executable(clothcmp main.cpp)
target_link_libraries(clothcmp PRIVATE clothcmp_compare CLI11::CLI11)
# build/clothcmp, where the README says it is.
set_target_properties(clothcmp PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
