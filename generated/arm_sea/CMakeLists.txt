# CMakeLists.txt: generated from templates/CMakeLists.txt.j2 by rfsea-gen 0.1.0.
# Do not edit: change the topology file and run `rfsea-gen generate arm_sea.toml`.
#
# Rotary SEA lifting an arm against gravity, with Coulomb friction on the motor
# Topology file arm_sea.toml, sha256 9f3e58baf7ce7d7f465e051ee8d7de56fe3184e55a4db2a00cc831c04400941c
#
# Use, from the firmware's CMakeLists.txt:
#   add_subdirectory(path/to/generated/arm_sea)
#   target_link_libraries(firmware PRIVATE arm_sea_observer)
# and #include "arm_sea_observer.h", "arm_sea_observer_q.h".
# The headers are C99 (header-only, static inline); never build them with
# -ffast-math (they refuse to compile).
cmake_minimum_required(VERSION 3.13)

add_library(arm_sea_observer INTERFACE)
target_include_directories(arm_sea_observer INTERFACE "${CMAKE_CURRENT_LIST_DIR}")
target_compile_features(arm_sea_observer INTERFACE c_std_99)
