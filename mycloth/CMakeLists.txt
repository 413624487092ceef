add_library(mycloth STATIC
  forces.cpp
  integrate.cpp
  symplectic_euler.cpp
  implicit_euler.cpp
  implicit_euler_linear.cpp
  xpbd.cpp
  self_collision.cpp
  collide.cpp
  collide_bullet.cpp
  constraints.cpp
  check.cpp
  step.cpp
  solver.cpp
)
target_link_libraries(mycloth PUBLIC clothcmp_core)
# sqrt without errno lets the spring loops vectorise; no value changes (no negative roots).
target_compile_options(mycloth PRIVATE -fno-math-errno ${kernel_cxx_flags})
# Wider vectors change no result: each lane rounds as the scalar code does, and with
# -ffp-contract=off and no -ffast-math the compiler neither fuses nor reorders sums.
if(CLOTHCMP_NATIVE)
  target_compile_options(mycloth PRIVATE -march=native)
  # The explicit stages' loops are bound by the divider (sqrt and division), whose
  # throughput per double is twice as high on 512-bit vectors as on 256-bit ones on this
  # machine (bench/step_bench.cpp measures it). GCC's tuning for AMD would choose 256 bits.
  set_source_files_properties(forces.cpp integrate.cpp symplectic_euler.cpp constraints.cpp
    self_collision.cpp collide.cpp check.cpp PROPERTIES COMPILE_OPTIONS "-mprefer-vector-width=512")
  # GCC (12 here) takes the _mm512_undefined_pd() inside its own AVX-512 intrinsics for
  # an uninitialised variable.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    set_property(SOURCE forces.cpp integrate.cpp symplectic_euler.cpp constraints.cpp
      self_collision.cpp collide.cpp APPEND PROPERTY COMPILE_OPTIONS -Wno-maybe-uninitialized)
  endif()
endif()
