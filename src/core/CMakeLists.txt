terranav_add_module(core
  SOURCES backend.cc camera.cc dataset.cc image_io.cc json_io.cc log.cc output_transaction.cc
          thread_pool.cc timing.cc
  DEPS Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs Threads::Threads
       nlohmann_json::nlohmann_json)
