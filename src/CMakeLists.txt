# Modules in layer order (ARCHITECTURE.md): each may use only those above it in this list.
add_subdirectory(core)
add_subdirectory(gpu)
add_subdirectory(stereo)

# Umbrella target: terranav::terranav links every module that was built.
add_library(terranav_all INTERFACE)
add_library(terranav::terranav ALIAS terranav_all)
set_target_properties(terranav_all PROPERTIES EXPORT_NAME terranav)
target_link_libraries(terranav_all INTERFACE terranav_core terranav_gpu terranav_stereo)
install(TARGETS terranav_all EXPORT terranavTargets)
