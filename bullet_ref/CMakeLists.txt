#The only target that sees Bullet's headers (PRIVATE: bullet_ref.h is Bullet-free).
add_library(bullet_ref STATIC mapping.cpp body.cpp classic.cpp deformable.cpp solver.cpp)
    target_link_libraries(bullet_ref PUBLIC clothcmp_core PRIVATE PkgConfig::BULLET)
