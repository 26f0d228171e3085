# The offline stage: one static library per component (so a component builds and tests on its own), all
# gathered in the `offline` interface target. No Vulkan, no windows.
function(dh_offline_component name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  if(NOT sources)  # a component not written yet is an empty interface
    add_library(offline_${name} INTERFACE)
    target_include_directories(offline_${name} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
    target_link_libraries(offline_${name} INTERFACE Eigen3::Eigen ${ARGN})
    return()
  endif()
  add_library(offline_${name} STATIC ${sources})
  target_include_directories(offline_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(offline_${name} PUBLIC Eigen3::Eigen ${ARGN})
  dh_warnings(offline_${name})
endfunction()

dh_offline_component(common)
dh_offline_component(formats offline_common nlohmann_json::nlohmann_json TinyGLTF::TinyGLTF OpenEXR::OpenEXR
                     tinyobjloader::tinyobjloader PkgConfig::stb)
dh_offline_component(sparse offline_common offline_formats nlohmann_json::nlohmann_json)
dh_offline_component(synth offline_formats offline_dense)
dh_offline_component(dense offline_sparse offline_formats nanoflann::nanoflann embree)
dh_offline_component(track offline_formats offline_sparse)
dh_offline_component(speech offline_formats PkgConfig::espeak)

add_library(offline INTERFACE)
target_link_libraries(offline INTERFACE offline_common offline_formats offline_sparse offline_synth
                      offline_dense offline_track offline_speech)
