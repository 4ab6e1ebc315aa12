# CMakeLists.txt: generated from templates/CMakeLists.txt.j2 by rfsea-gen 0.1.0.
# Do not edit: change the topology file and run `rfsea-gen generate arm_sea.toml`.
#
# Rotary SEA lifting an arm against gravity, with Coulomb friction on the motor
# Topology file arm_sea.toml, sha256 38185cffdc1795296d7b5971f29b4940443144a32014f52a9d75bf01c5d574f3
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
