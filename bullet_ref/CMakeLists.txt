# The only target that sees Bullet's headers.
add_library(bullet_ref STATIC
  solver.cpp
)
target_link_libraries(bullet_ref PUBLIC clothcmp_core PRIVATE PkgConfig::BULLET)
