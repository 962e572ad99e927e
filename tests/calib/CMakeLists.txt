# calib tests: relative calibration on simulated lander pairs (accuracy against the true head).
if(TERRANAV_WITH_EGL)
  terranav_add_test(calib_lander_test SOURCES calib_lander_test.cc DEPS terranav_calib terranav_sim
                    LABELS accuracy)
endif()
