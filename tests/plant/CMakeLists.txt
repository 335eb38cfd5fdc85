lvi_add_gtest(bullet_plant_test SOURCES bullet_plant_test.cc LIBS lvi_plant_core lvi_model)
lvi_add_alloc_gtest(bullet_plant_alloc_test SOURCES bullet_plant_alloc_test.cc LIBS lvi_plant_core_nomalloc lvi::bullet)
lvi_add_gtest(command_filter_test SOURCES command_filter_test.cc LIBS lvi_plant_core lvi_model)
lvi_add_gtest(plant_lcm_test SOURCES plant_lcm_test.cc LIBS lvi_plant_lcm lvi_model)
lvi_add_gtest(plant_config_test SOURCES plant_config_test.cc LIBS lvi_plant_config)
lvi_add_gtest(safe_stop_test SOURCES safe_stop_test.cc LIBS lvi_plant_core lvi_model)
lvi_add_gtest(safe_stop_kill_test SOURCES safe_stop_kill_test.cc LIBS lvi_control lvi_plant_core lvi_model)
# Issue 15: hard stops of every joint from both sides, at speed, 1 and 4 substeps.
lvi_add_gtest(hard_stop_test SOURCES hard_stop_test.cc LIBS lvi_plant_lcm lvi_plant_core lvi_model)
