# CMakeLists.txt: generated from templates/CMakeLists.txt.j2 by rfsea-gen 0.1.0.
# Do not edit: change the topology file and run `rfsea-gen generate rfsea_twomass.toml`.
#
# Reaction-force-sensing SEA, two-mass model: massless housing on the spring
# Topology file rfsea_twomass.toml, sha256 7e38efeab32c9c9051675510fea6a438d3b98d4aa3a7fb6654d65641eb589591
#
# Use, from the firmware's CMakeLists.txt:
#   add_subdirectory(path/to/generated/rfsea_twomass)
#   target_link_libraries(firmware PRIVATE rfsea_twomass_observer)
# and #include "rfsea_twomass_observer.h", "rfsea_twomass_control.h", "rfsea_twomass_observer_q.h".
# The headers are C99 (header-only, static inline); never build them with
# -ffast-math (they refuse to compile).
cmake_minimum_required(VERSION 3.13)

add_library(rfsea_twomass_observer INTERFACE)
target_include_directories(rfsea_twomass_observer INTERFACE "${CMAKE_CURRENT_LIST_DIR}")
target_compile_features(rfsea_twomass_observer INTERFACE c_std_99)
