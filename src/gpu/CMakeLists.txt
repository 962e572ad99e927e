terranav_add_module(gpu
  SOURCES context.cc buffer.cc kernel.cc recorder.cc query_timer.cc
  DEPS terranav_core Vulkan::Vulkan
  PRIVATE_DEPS terranav_shaders)
