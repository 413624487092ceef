# compare/: one library per concern, in sub-folders. A folder's library links only the
# folders below it, and no file includes a header of a folder its library does not link
# (tests/layout_test.cpp checks every include against this graph).
#
#   figures  draw                       the figure table; pictures, PNG, fonts, HTML, plots
#   run                                 the solver registry, running a solver, run directories
#   comparison                          runs compared frame by frame, the report, warnings
#   verdict                             error bars from step refinement, the matched model
#   sweep  stability  regress           speed against error; hard cases; baselines
#   cli                                 one thin file per command
#
# The folders' sources compile once (they see no Bullet header) and link twice: with
# bullet_ref into build/clothcmp, and with bullet_ref_float into build/clothcmp-float.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)
pkg_check_modules(LIBPNG REQUIRED IMPORTED_TARGET libpng)
find_package(OpenSSL REQUIRED)  # SHA-256 of a baseline's final states

set(compare_folders "")
set(compare_links "")
# clothcmp_folder(NAME SOURCES file... DEPENDS folder... [LINKS target...]): the object
# library clothcmp_NAME of compare/NAME/, which may use the folders it DEPENDS on (and,
# through them, theirs) and the external LINKS.
function(clothcmp_folder name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "" "SOURCES;DEPENDS;LINKS")
  list(TRANSFORM arg_SOURCES PREPEND ${name}/)
  add_library(clothcmp_${name} OBJECT ${arg_SOURCES})
  set(folder_targets "")
  foreach(dependency ${arg_DEPENDS})
    list(APPEND folder_targets clothcmp_${dependency})
  endforeach()
  target_link_libraries(clothcmp_${name} PUBLIC clothcmp_core mycloth Threads::Threads
    ${folder_targets} ${arg_LINKS})
  clothcmp_precompile(clothcmp_${name})
  list(JOIN arg_DEPENDS "," dependencies)
  set_property(GLOBAL APPEND PROPERTY clothcmp_folder_graph "${name}:${dependencies}")
  set(compare_folders ${compare_folders} ${name} PARENT_SCOPE)
  set(compare_links ${compare_links} ${arg_LINKS} PARENT_SCOPE)
endfunction()

clothcmp_folder(figures SOURCES figures.cpp)
clothcmp_folder(draw
  SOURCES image.cpp html.cpp font.cpp render.cpp plot_axis.cpp plot_overlap.cpp plot_layout.cpp plot.cpp
    work_precision_plot.cpp
  LINKS PkgConfig::OSMESA PkgConfig::FREETYPE PkgConfig::LIBPNG)
clothcmp_folder(run
  SOURCES solvers.cpp builtin_solvers.cpp run.cpp run_dir.cpp output_dir.cpp progress.cpp
    resources.cpp program.cpp parallel.cpp
  DEPENDS figures)
clothcmp_folder(comparison
  SOURCES compare.cpp report.cpp pictures.cpp warnings.cpp
  DEPENDS run figures draw)
clothcmp_folder(verdict
  SOURCES observed_order.cpp tolerance.cpp refinement.cpp verdict_tables.cpp matched.cpp
    headline.cpp compare_scene.cpp
  DEPENDS comparison)
clothcmp_folder(sweep
  SOURCES measure.cpp settings.cpp grid.cpp errors.cpp orders.cpp same_model.cpp verdict.cpp
    pareto.cpp result.cpp twin.cpp assemble.cpp execute.cpp plan.cpp outputs.cpp
  DEPENDS verdict)
clothcmp_folder(stability
  SOURCES stability_suite.cpp max_step.cpp max_step_plot.cpp forensics_picture.cpp
  DEPENDS comparison)
clothcmp_folder(regress
  SOURCES baseline.cpp baseline_file.cpp regress.cpp image_diff.cpp work_tree_commit.cpp
    directory_swap.cpp failure_report.cpp
  DEPENDS comparison
  LINKS OpenSSL::Crypto)
# What a baseline's provenance records of the build: the flags that change results.
string(TOUPPER "${CMAKE_BUILD_TYPE}" build_type)
set_property(SOURCE regress/baseline.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  "CLOTHCMP_BUILD_FLAGS=\"${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${build_type}}, native kernels ${CLOTHCMP_NATIVE}\"")

clothcmp_folder(cli
  SOURCES main.cpp command.cpp picture_flags.cpp run_command.cpp compare_command.cpp
    render_command.cpp solvers_command.cpp sweep_command.cpp stability_command.cpp
    regress_command.cpp usage_errors.cpp
  DEPENDS sweep stability regress
  LINKS CLI11::CLI11)
if(CLOTHCMP_PCH)
  target_precompile_headers(clothcmp_cli PRIVATE <CLI/CLI.hpp>)
endif()
list(REMOVE_ITEM compare_folders cli)
list(REMOVE_ITEM compare_links CLI11::CLI11)
set(CLOTHCMP_COMPARE_FOLDERS ${compare_folders} PARENT_SCOPE)

# clothcmp_compare (every folder but cli, with bullet_ref) and build/clothcmp, where the
# README says it is; the same for single-precision Bullet when the twin is built.
function(clothcmp_variant library bullet executable)
  set(objects "")
  foreach(folder ${compare_folders})
    list(APPEND objects $<TARGET_OBJECTS:clothcmp_${folder}>)
  endforeach()
  add_library(${library} STATIC ${objects})
  target_link_libraries(${library} PUBLIC clothcmp_core mycloth Threads::Threads ${compare_links}
    ${bullet})
  add_executable(${executable} $<TARGET_OBJECTS:clothcmp_cli>)
  target_link_libraries(${executable} PRIVATE ${library} CLI11::CLI11)
  set_target_properties(${executable} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
endfunction()
clothcmp_variant(clothcmp_compare bullet_ref clothcmp)
if(TARGET bullet_ref_float)
  clothcmp_variant(clothcmp_compare_float bullet_ref_float clothcmp-float)
endif()
