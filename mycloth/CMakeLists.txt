add_library(mycloth STATIC
  forces.cpp
  integrate.cpp
  symplectic_euler.cpp
  implicit_euler.cpp
  xpbd.cpp
  self_collision.cpp
  collide.cpp
  constraints.cpp
  check.cpp
  step.cpp
  solver.cpp
)
target_link_libraries(mycloth PUBLIC clothcmp_core)
# sqrt without errno lets the spring loops vectorise; no value changes (no negative roots).
target_compile_options(mycloth PRIVATE -fno-math-errno)
# Wider vectors change no result: each lane rounds as the scalar code does, and with
# -ffp-contract=off and no -ffast-math the compiler neither fuses nor reorders sums.
if(CLOTHCMP_NATIVE)
  target_compile_options(mycloth PRIVATE -march=native)
endif()
