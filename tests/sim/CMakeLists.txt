terranav_add_test(sim_terrain_test SOURCES sim_terrain_test.cc DEPS terranav_sim LABELS unit accuracy)
terranav_add_test(sim_groundtruth_test SOURCES sim_groundtruth_test.cc DEPS terranav_sim LABELS accuracy)
terranav_add_test(sim_scenario_test SOURCES sim_scenario_test.cc DEPS terranav_sim nlohmann_json::nlohmann_json
                  LABELS unit accuracy)
terranav_add_test(sim_dem_realdata_test SOURCES sim_dem_realdata_test.cc DEPS terranav_sim GDAL::GDAL
                  LABELS realdata accuracy)

# The CLI end to end on tiny sizes: every simulate subcommand, and bad input exit codes.
set(_sim_cli_out ${CMAKE_CURRENT_BINARY_DIR}/cli_out)
add_test(NAME sim_cli_lander COMMAND terranav simulate lander -o ${_sim_cli_out}/lander --seed 2 --extent 16
         --posting 0.05 --image-size 64 --rings 1)
add_test(NAME sim_cli_traverse COMMAND terranav simulate traverse -o ${_sim_cli_out}/traverse --seed 2 --extent 16
         --posting 0.05 --width 96 --height 72 --duration 1 --path "0,-3;1,0")
add_test(NAME sim_cli_view COMMAND terranav simulate view -o ${_sim_cli_out}/view --seed 2 --extent 16 --posting 0.05
         --rover "2,2,45")
add_test(NAME sim_cli_terrain COMMAND terranav simulate terrain -o ${_sim_cli_out}/terrain --seed 2 --extent 8)
# Bad input exits with the documented codes: 2 for an impossible path, 3 for an unreadable DEM.
add_test(NAME sim_cli_impossible_path COMMAND sh -c "$<TARGET_FILE:terranav> simulate traverse -o ${_sim_cli_out}/bad --extent 16 --path '0,0;40,0'; test $? -eq 2")
add_test(NAME sim_cli_unknown_dem COMMAND sh -c "$<TARGET_FILE:terranav> simulate terrain -o ${_sim_cli_out}/bad2 --dem ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt; test $? -eq 3")
# The global --threads option, before or after the subcommand; a negative count exits 2.
add_test(NAME cli_threads_option COMMAND sh -c "$<TARGET_FILE:terranav> --threads 1 simulate terrain -o ${_sim_cli_out}/threads1 --seed 2 --extent 8 && $<TARGET_FILE:terranav> simulate terrain -o ${_sim_cli_out}/threads2 --seed 2 --extent 8 --threads 2 && cmp ${_sim_cli_out}/threads1/true_terrain.tif ${_sim_cli_out}/threads2/true_terrain.tif && { $<TARGET_FILE:terranav> --threads -1 devices; test $? -eq 2; }")
set_tests_properties(sim_cli_lander sim_cli_traverse sim_cli_view sim_cli_terrain sim_cli_impossible_path
                     sim_cli_unknown_dem cli_threads_option PROPERTIES LABELS "unit" TIMEOUT 120)
