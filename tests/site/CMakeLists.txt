# Site module tests: ray casting (reference accuracy, fast CPU and Vulkan parity), the gridding
# baseline, the lander DEM pipeline and CLI, the mesh and the DEM's pictures.
