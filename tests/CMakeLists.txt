find_package(GTest REQUIRED)
include(GoogleTest)

# One test program per stage or component: tests/<name>_test.cpp.
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(source ${test_sources})
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE clothcmp_compare GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    CLOTHCMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    CLOTHCMP_BINARY="$<TARGET_FILE:clothcmp>")
  add_dependencies(${name} clothcmp)
  gtest_discover_tests(${name} WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
    DISCOVERY_TIMEOUT 30)
endforeach()
