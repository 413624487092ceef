add_library(mycloth STATIC
  forces.cpp
  integrate.cpp
  self_collision.cpp
  collide.cpp
  constraints.cpp
  check.cpp
  step.cpp
  solver.cpp
)
target_link_libraries(mycloth PUBLIC clothcmp_core)
