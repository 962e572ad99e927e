terranav_add_test(sim_terrain_test SOURCES sim_terrain_test.cc DEPS terranav_sim LABELS unit accuracy)
terranav_add_test(sim_groundtruth_test SOURCES sim_groundtruth_test.cc DEPS terranav_sim LABELS accuracy)
terranav_add_test(sim_scenario_test SOURCES sim_scenario_test.cc DEPS terranav_sim nlohmann_json::nlohmann_json
                  LABELS unit accuracy)
terranav_add_test(sim_odometry_test SOURCES sim_odometry_test.cc DEPS terranav_sim LABELS unit accuracy)
terranav_add_test(sim_dem_realdata_test SOURCES sim_dem_realdata_test.cc DEPS terranav_sim GDAL::GDAL
                  LABELS realdata accuracy)
# simulate lander's calibration-experiment options through the binary: the paper's command at a
# test's size (realdata: the Mars panorama; ~1.5 s) and every new option's bad values.
terranav_add_test(sim_lander_cli_test SOURCES sim_lander_cli_test.cc DEPS terranav_sim nlohmann_json::nlohmann_json
                  LABELS unit cli realdata accuracy)
add_dependencies(sim_lander_cli_test terranav)
target_compile_definitions(sim_lander_cli_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>")

# The CLI end to end on tiny sizes: every simulate subcommand, and bad input exit codes.
set(_sim_cli_out ${CMAKE_CURRENT_BINARY_DIR}/cli_out)
add_test(NAME sim_cli_lander COMMAND terranav simulate lander -o ${_sim_cli_out}/lander --seed 2 --extent-m 16
         --posting-m 0.05 --image-size-px 64 --rings 1)
add_test(NAME sim_cli_traverse COMMAND terranav simulate traverse -o ${_sim_cli_out}/traverse --seed 2 --extent-m 16
         --posting-m 0.05 --width-px 96 --height-px 72 --duration-s 1 --path-xy-m "0,-3;1,0")
add_test(NAME sim_cli_view COMMAND terranav simulate view -o ${_sim_cli_out}/view --seed 2 --extent-m 16 --posting-m 0.05
         --rover-x-m 2 --rover-y-m 2 --rover-heading-deg 45)
add_test(NAME sim_cli_terrain COMMAND terranav simulate terrain --output ${_sim_cli_out}/terrain --seed 2 --extent-m 8)
# The previous release's names still work for one release, each with one deprecation line.
add_test(NAME sim_cli_deprecated_flags COMMAND sh -c "mkdir -p ${_sim_cli_out} && $<TARGET_FILE:terranav> simulate terrain --out ${_sim_cli_out}/old --seed 2 --extent 8 --posting 0.1 2>${_sim_cli_out}/old.err && test -f ${_sim_cli_out}/old/manifest.json && test $(grep -c deprecated ${_sim_cli_out}/old.err) -eq 3")
# The odometry model's flags land in the manifest (the rover's specification), same seed same
# bytes; a bad value exits 2 naming its option.
add_test(NAME sim_cli_traverse_odometry_model COMMAND sh -c "set -e; for d in odo1 odo2; do $<TARGET_FILE:terranav> simulate traverse -o ${_sim_cli_out}/$d --seed 4 --extent-m 16 --posting-m 0.05 --width-px 32 --height-px 24 --duration-s 1 --path-xy-m '0,-3;1,0' --slip-mean 0.125 --slip-sigma 0.0625 --slip-slope-gain-per-deg 0.03125 --gyro-bias-deg-per-s 0.25 --gyro-noise-deg-per-sqrt-s 0.015625 --gravity-noise-deg 0.5; done; cmp ${_sim_cli_out}/odo1/manifest.json ${_sim_cli_out}/odo2/manifest.json; cmp ${_sim_cli_out}/odo1/odometry.csv ${_sim_cli_out}/odo2/odometry.csv; for kv in '\"slip_mean\": 0.125' '\"slip_sigma\": 0.0625' '\"slip_slope_gain_per_deg\": 0.03125' '\"gyro_bias_deg_per_s\": 0.25' '\"gyro_noise_deg_per_sqrt_s\": 0.015625' '\"gravity_noise_deg\": 0.5'; do grep -q \"$kv\" ${_sim_cli_out}/odo1/manifest.json; done")
foreach(_bad "--slip-mean;-0.1" "--slip-mean;0.9" "--slip-sigma;nan" "--slip-slope-gain-per-deg;-1" "--gyro-bias-deg-per-s;-0.01"
        "--gyro-bias-deg-per-s;inf" "--gyro-noise-deg-per-sqrt-s;-1" "--gravity-noise-deg;20")
  list(GET _bad 0 _flag)
  list(GET _bad 1 _value)
  string(MAKE_C_IDENTIFIER "${_flag}_${_value}" _id)
  add_test(NAME sim_cli_bad_odometry${_id} COMMAND sh -c "$<TARGET_FILE:terranav> simulate traverse -o ${_sim_cli_out}/bad_odo --extent-m 16 ${_flag} ${_value} 2>${_sim_cli_out}/bad_odo${_id}.err; rc=$?; test $rc -eq 2 && grep -q -- '${_flag}' ${_sim_cli_out}/bad_odo${_id}.err && test ! -e ${_sim_cli_out}/bad_odo")
  set_tests_properties(sim_cli_bad_odometry${_id} PROPERTIES LABELS "unit;cli" TIMEOUT 60)
endforeach()
# Bad input exits with the documented codes: 2 for an impossible path or no output, 3 for an unreadable DEM.
add_test(NAME sim_cli_impossible_path COMMAND sh -c "$<TARGET_FILE:terranav> simulate traverse -o ${_sim_cli_out}/bad --extent-m 16 --path-xy-m '0,0;40,0'; test $? -eq 2")
add_test(NAME sim_cli_no_output COMMAND sh -c "$<TARGET_FILE:terranav> simulate terrain --extent-m 8; test $? -eq 2")
add_test(NAME sim_cli_unknown_dem COMMAND sh -c "$<TARGET_FILE:terranav> simulate terrain -o ${_sim_cli_out}/bad2 --dem ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt; test $? -eq 3")
# The global --threads option, before or after the subcommand; a negative count exits 2.
add_test(NAME cli_threads_option COMMAND sh -c "$<TARGET_FILE:terranav> --threads 1 simulate terrain -o ${_sim_cli_out}/threads1 --seed 2 --extent-m 8 && $<TARGET_FILE:terranav> simulate terrain -o ${_sim_cli_out}/threads2 --seed 2 --extent-m 8 --threads 2 && cmp ${_sim_cli_out}/threads1/truth/terrain.tif ${_sim_cli_out}/threads2/truth/terrain.tif && { $<TARGET_FILE:terranav> --threads -1 devices; test $? -eq 2; }")
set_tests_properties(sim_cli_lander sim_cli_traverse sim_cli_traverse_odometry_model sim_cli_view sim_cli_terrain sim_cli_deprecated_flags
                     sim_cli_impossible_path sim_cli_no_output sim_cli_unknown_dem cli_threads_option
                     PROPERTIES LABELS "unit;cli" TIMEOUT 120)
