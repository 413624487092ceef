# clothcmp_compare: running solvers on scenes and writing run outputs; clothcmp: the CLI.
add_library(clothcmp_compare STATIC
  solvers.cpp
  run.cpp
  progress.cpp
  compare.cpp
)
target_link_libraries(clothcmp_compare PUBLIC clothcmp_core mycloth bullet_ref Threads::Threads)

add_executable(clothcmp main.cpp)
target_link_libraries(clothcmp PRIVATE clothcmp_compare CLI11::CLI11)
# build/clothcmp, where the README says it is.
set_target_properties(clothcmp PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
