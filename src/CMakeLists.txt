# Modules in layer order (ARCHITECTURE.md): each may use only those above it in this list.
add_subdirectory(core)
add_subdirectory(gpu)
add_subdirectory(stereo)
add_subdirectory(terrain)
if(TERRANAV_WITH_EGL)
  add_subdirectory(render)
endif()
add_subdirectory(horizon)
add_subdirectory(plan)
add_subdirectory(site)
if(TERRANAV_WITH_EGL)
  add_subdirectory(sim)
endif()

# The internal headers of every module, for white-box tests and benchmarks only (never the CLI
# or an installed consumer).
add_library(terranav_all_internal INTERFACE)
get_property(internal_targets GLOBAL PROPERTY TERRANAV_INTERNAL_TARGETS)
target_link_libraries(terranav_all_internal INTERFACE ${internal_targets})

# Umbrella target: terranav::terranav links every module that was built.
add_library(terranav_all INTERFACE)
add_library(terranav::terranav ALIAS terranav_all)
set_target_properties(terranav_all PROPERTIES EXPORT_NAME terranav)
target_link_libraries(terranav_all INTERFACE terranav_core terranav_gpu terranav_stereo)
target_link_libraries(terranav_all INTERFACE terranav_terrain)
target_link_libraries(terranav_all INTERFACE terranav_horizon)
target_link_libraries(terranav_all INTERFACE terranav_plan)
target_link_libraries(terranav_all INTERFACE terranav_site)
if(TERRANAV_WITH_EGL)
  target_link_libraries(terranav_all INTERFACE terranav_render terranav_sim)
endif()
install(TARGETS terranav_all EXPORT terranavTargets)
