# CMakeLists.txt: generated from templates/CMakeLists.txt.j2 by rfsea-gen 0.1.0.
# Do not edit: change the topology file and run `rfsea-gen generate rfsea.toml`.
#
# Reaction-force-sensing SEA, unlumped model: the motor housing floats on the spring
# Topology file rfsea.toml, sha256 896713506f6d8ab11a3834d37db044faa7931000bbc518ec727ebc01a0f35df9
#
# Use, from the firmware's CMakeLists.txt:
#   add_subdirectory(path/to/generated/rfsea)
#   target_link_libraries(firmware PRIVATE rfsea_observer)
# and #include "rfsea_observer.h", "rfsea_control.h", "rfsea_observer_q.h".
# The headers are C99 (header-only, static inline); never build them with
# -ffast-math (they refuse to compile).
cmake_minimum_required(VERSION 3.13)

add_library(rfsea_observer INTERFACE)
target_include_directories(rfsea_observer INTERFACE "${CMAKE_CURRENT_LIST_DIR}")
target_compile_features(rfsea_observer INTERFACE c_std_99)
