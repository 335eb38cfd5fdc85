# Plant: Bullet physics core (pure), LCM adapter and loops, and the lvi_plant binary.

# Pure core: no LCM, no clock.
add_library(lvi_plant_core bullet_plant.cc command_filter.cc)
target_include_directories(lvi_plant_core PUBLIC ${LVI_SOURCE_DIR})
target_link_libraries(lvi_plant_core
  PUBLIC lvi_model Eigen3::Eigen
  PRIVATE lvi::bullet lvi_warnings)

