find_package(GTest REQUIRED)
include(GoogleTest)

# What each test program links, by the start of its name: "PREFIX:LIBRARY,LIBRARY...".
# The first row whose prefix matches wins, so the more specific rows come first. A test
# links only what it tests; "clothcmp" in a row means the test runs the clothcmp binary
# (it is built first and its path given as CLOTHCMP_BINARY). A test no row matches is a
# configure error: give it a row.
set(test_links
  "layout_:clothcmp_core"  # reads the source tree and compare/'s folder graph
  "mycloth_:mycloth"
  "core_:clothcmp_core"
  "scene_:clothcmp_core"
  "energy_:clothcmp_core"
  "metrics_:clothcmp_core"
  "run_files_signal_:clothcmp_core,clothcmp"  # also interrupts `clothcmp run`
  "run_files_:clothcmp_core"
  "bullet_sag_:bullet_ref,mycloth"  # compares Bullet's sag with mycloth's
  "bullet_:bullet_ref"
  "compare_image_diff_:clothcmp_compare"  # pure: needs no clothcmp binary
  "compare_:clothcmp_compare,clothcmp"
  "cli_:clothcmp_compare,clothcmp"
  "run_test:clothcmp_compare,clothcmp"
  "run_dir_:clothcmp_compare"
  "report_plots_:clothcmp_compare"  # the plot module and report_html, no binary
  "report_pictures_:clothcmp_compare"  # which frames are drawn, no binary
  "report_test:clothcmp_compare,clothcmp"
  "render_test:clothcmp_compare,clothcmp"
  "max_step_:clothcmp_compare"
  "forensics_picture_test:clothcmp_compare,clothcmp"
  "stability_test:clothcmp_compare,clothcmp"
  "registry_:clothcmp_compare,clothcmp"
)

# The test programs' own files check what the libraries compute; the libraries are built as
# users get them. With GCC the tests compile at -O1: the build of the tests took 3 min 22 s
# instead of 5 min 29 s, and the suite ran no slower (docs/hardening.md).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_BUILD_TYPE STREQUAL "Release")
  set(default_test_flags -O1)
else()
  set(default_test_flags "")
endif()
set(CLOTHCMP_TEST_CXX_FLAGS "${default_test_flags}" CACHE STRING
    "Extra compile flags for the test programs' own files")
separate_arguments(test_cxx_flags UNIX_COMMAND "${CLOTHCMP_TEST_CXX_FLAGS}")

# One test program per stage or component: tests/<name>_test.cpp.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(source ${test_sources})
  get_filename_component(name ${source} NAME_WE)
  set(libraries "")
  foreach(row ${test_links})
    string(FIND "${row}" ":" colon)
    string(SUBSTRING "${row}" 0 ${colon} prefix)
    string(FIND "${name}" "${prefix}" at)
    if(at EQUAL 0)
      math(EXPR start "${colon} + 1")
      string(SUBSTRING "${row}" ${start} -1 libraries)
      string(REPLACE "," ";" libraries "${libraries}")
      break()
    endif()
  endforeach()
  if(NOT libraries)
    message(FATAL_ERROR "tests/${name}.cpp: no row of test_links in tests/CMakeLists.txt "
                        "matches its name; add one naming the libraries it tests")
  endif()

  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${test_cxx_flags})
  # One precompiled header for every test program (their flags are the same).
  if(CLOTHCMP_PCH)
    if(NOT pch_donor)
      clothcmp_precompile(${name} <gtest/gtest.h>)
      set(pch_donor ${name})
    else()
      target_precompile_headers(${name} REUSE_FROM ${pch_donor})
    endif()
  endif()
  target_compile_definitions(${name} PRIVATE CLOTHCMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if("clothcmp" IN_LIST libraries)
    list(REMOVE_ITEM libraries clothcmp)
    target_compile_definitions(${name} PRIVATE CLOTHCMP_BINARY="$<TARGET_FILE:clothcmp>")
    add_dependencies(${name} clothcmp)
  endif()
  target_link_libraries(${name} PRIVATE ${libraries} GTest::gtest_main)
  # The stability suite holds the two longest tests (six solvers through each canonical
  # 3 s drape, about 40 s each): a higher COST makes ctest start its tests first, so they
  # do not run alone at the end of a parallel run.
  set(cost 0)
  if(name STREQUAL "stability_test")
    set(cost 100)
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    DISCOVERY_TIMEOUT 30 PROPERTIES COST ${cost})
endforeach()

# compare/'s folder graph as its CMakeLists.txt declares it, for tests/layout_test.cpp.
get_property(folder_graph GLOBAL PROPERTY clothcmp_folder_graph)
list(JOIN folder_graph "|" folder_graph)
target_compile_definitions(layout_test PRIVATE CLOTHCMP_FOLDER_GRAPH="${folder_graph}")

# The single-precision Bullet build, for the test that holds it to the double baselines.
if(TARGET clothcmp-float)
  target_compile_definitions(cli_regress_test PRIVATE
                             CLOTHCMP_FLOAT_BINARY="$<TARGET_FILE:clothcmp-float>")
  add_dependencies(cli_regress_test clothcmp-float)
endif()

# ctest -L regression: the reduced canonical scenes against their stored baselines, each
# build by what holds for it (the float build across builds: the measured class).
add_test(NAME regression.reduced
  COMMAND clothcmp regress tests/regression --baselines tests/baselines -q
          -o ${CMAKE_CURRENT_BINARY_DIR}/regress --junit ${CMAKE_CURRENT_BINARY_DIR}/regress.xml
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(regression.reduced PROPERTIES LABELS regression)
if(TARGET clothcmp-float)
  add_test(NAME regression.reduced_float
    COMMAND clothcmp-float regress tests/regression --baselines tests/baselines -q
            --tolerance measured -o ${CMAKE_CURRENT_BINARY_DIR}/regress-float
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(regression.reduced_float PROPERTIES LABELS regression)
endif()

# ctest -L regression: each model term scaled by 1 % alone fails the reduced set with a
# check that names it (one test per term, run side by side), and the tool that measures the
# coverage table of docs/regress.md (scripts/regress_sensitivity.sh).
foreach(tool regress_coverage regress_sensitivity)
  add_executable(${tool} ${tool}.cpp)
  target_compile_options(${tool} PRIVATE ${test_cxx_flags})
  target_compile_definitions(${tool} PRIVATE CLOTHCMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             CLOTHCMP_BINARY="$<TARGET_FILE:clothcmp>")
  add_dependencies(${tool} clothcmp)
  target_link_libraries(${tool} PRIVATE clothcmp_core)
endforeach()
target_link_libraries(regress_coverage PRIVATE GTest::gtest_main)
gtest_discover_tests(regress_coverage WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  TEST_PREFIX regression.coverage. DISCOVERY_TIMEOUT 30 PROPERTIES LABELS regression)
