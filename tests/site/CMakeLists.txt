# Site module tests: ray casting (reference accuracy, fast CPU and Vulkan parity), the gridding
# baseline, the lander DEM pipeline and CLI, the mesh and the DEM's pictures.

# Vulkan ray casting against the CPU reference and against itself batched and in strips.
terranav_add_test(site_raycast_parity_test SOURCES raycast_parity_test.cc
  DEPS terranav_site LABELS gpu parity)
