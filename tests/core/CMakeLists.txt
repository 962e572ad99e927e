terranav_add_test(core_test
  SOURCES image_test.cc camera_test.cc dataset_test.cc json_io_test.cc image_io_test.cc misc_test.cc thread_pool_test.cc
          images_compare_test.cc output_transaction_test.cc readers_test.cc head_model_test.cc
  DEPS terranav_core
  LABELS unit)
target_link_libraries(core_test PRIVATE opencv_calib3d)
