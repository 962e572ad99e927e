terranav_add_test(core_test
  SOURCES image_test.cc camera_test.cc dataset_test.cc json_io_test.cc image_io_test.cc misc_test.cc thread_pool_test.cc
          images_compare_test.cc output_transaction_test.cc readers_test.cc head_model_test.cc
  DEPS terranav_core
  LABELS unit)
target_link_libraries(core_test PRIVATE opencv_calib3d)
# The dataset manifest fuzzer's seeds must stay valid manifests of the schema (dataset_test.cc).
target_compile_definitions(core_test PRIVATE
                           TN_DATASET_MANIFEST_SEEDS="${PROJECT_SOURCE_DIR}/tests/fuzz/seeds/dataset_manifest")
