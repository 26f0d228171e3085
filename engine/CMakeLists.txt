# The Vulkan engine: device set-up, GPU blending + normals, the face pass, render targets (headless now,
# a swapchain in the player). Knows nothing of files: it takes a DenseModel and coefficients.
find_package(glm REQUIRED CONFIG)
file(GLOB engine_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(engine STATIC ${engine_sources})
target_include_directories(engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(engine PUBLIC Vulkan::Vulkan glm::glm offline_common densehead_shaders)
dh_warnings(engine)
