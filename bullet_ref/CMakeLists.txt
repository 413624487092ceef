#The only target that sees Bullet's headers (PRIVATE: bullet_ref.h is Bullet-free).
add_library(bullet_ref STATIC mapping.cpp body.cpp classic.cpp deformable.cpp solver.cpp)
    target_link_libraries(bullet_ref PUBLIC clothcmp_core PRIVATE PkgConfig::BULLET)
# GCC 12 reports a false -Wmaybe-uninitialized inside Bullet's own btAlignedObjectArray
# copy (btModifiedGramSchmidt in the deformable headers), depending on what it inlines.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_property(SOURCE deformable.cpp APPEND PROPERTY COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()
