# CMakeLists.txt: generated from templates/CMakeLists.txt.j2 by rfsea-gen 0.1.0.
# Do not edit: change the topology file and run `rfsea-gen generate fsea.toml`.
#
# Force-sensing SEA: grounded stator, spring between the screw nut and the load
# Topology file fsea.toml, sha256 b93922aeaa9d8017396d2775abad017770c028cb0a57a303926e159f24513947
#
# Use, from the firmware's CMakeLists.txt:
#   add_subdirectory(path/to/generated/fsea)
#   target_link_libraries(firmware PRIVATE fsea_observer)
# and #include "fsea_observer.h", "fsea_control.h", "fsea_observer_q.h".
# The headers are C99 (header-only, static inline); never build them with
# -ffast-math (they refuse to compile).
cmake_minimum_required(VERSION 3.13)

add_library(fsea_observer INTERFACE)
target_include_directories(fsea_observer INTERFACE "${CMAKE_CURRENT_LIST_DIR}")
target_compile_features(fsea_observer INTERFACE c_std_99)
