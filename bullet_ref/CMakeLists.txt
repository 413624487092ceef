# The only targets that see Bullet's headers (PRIVATE: bullet_ref.h is Bullet-free).
set(bullet_ref_sources mapping.cpp klst_fit.cpp body.cpp classic.cpp deformable.cpp solver.cpp)
add_library(bullet_ref STATIC ${bullet_ref_sources})
target_link_libraries(bullet_ref PUBLIC clothcmp_core PRIVATE PkgConfig::BULLET)
target_compile_options(bullet_ref PRIVATE ${kernel_cxx_flags})
# The same sources against single-precision Bullet, for build/clothcmp-float.
if(TARGET PkgConfig::BULLET_FLOAT)
  add_library(bullet_ref_float STATIC ${bullet_ref_sources})
  target_link_libraries(bullet_ref_float PUBLIC clothcmp_core PRIVATE PkgConfig::BULLET_FLOAT)
  target_compile_options(bullet_ref_float PRIVATE ${kernel_cxx_flags})
endif()
# GCC 12 reports a false -Wmaybe-uninitialized inside Bullet's own btAlignedObjectArray
# copy (btModifiedGramSchmidt in the deformable headers), depending on what it inlines.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_property(SOURCE deformable.cpp APPEND PROPERTY COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()

# Regenerates klst_fit.h, the classic kLST calibration (docs/bullet-mapping.md):
#   clothcmp_calibrate_klst --grid 50 --out bullet_ref/klst_fit.h
# (one run took 17 minutes on 2 shared cores; --grid 20, about 3 minutes, does not transfer)
add_executable(clothcmp_calibrate_klst calibrate_klst.cpp)
target_link_libraries(clothcmp_calibrate_klst PRIVATE bullet_ref mycloth Threads::Threads)
target_compile_definitions(clothcmp_calibrate_klst PRIVATE
                           CLOTHCMP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
