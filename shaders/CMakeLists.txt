# Shaders: every shaders/<name>.<stage>.glsl is compiled to SPIR-V at build time with glslangValidator and
# embedded as a uint32_t array (generated embedded_shaders.{h,cpp}), so the program needs no shader files at
# run time. shared_layout.h is included by the GLSL and by the C++ engine.
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

file(GLOB shader_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.glsl)
file(GLOB shader_headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)  # included by the shaders
set(spv_dir ${CMAKE_CURRENT_BINARY_DIR}/spv)
set(spv_files)
foreach(src IN LISTS shader_sources)
  get_filename_component(file_name ${src} NAME)
  string(REGEX REPLACE "^(.+)\\.([a-z]+)\\.glsl$" "\\1_\\2" symbol ${file_name})
  string(REGEX REPLACE "^.+\\.([a-z]+)\\.glsl$" "\\1" stage ${file_name})
  set(spv ${spv_dir}/${symbol}.spv)
  add_custom_command(
    OUTPUT ${spv}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${spv_dir}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.2 -S ${stage} -I${CMAKE_CURRENT_SOURCE_DIR}
            ${src} -o ${spv}
    DEPENDS ${src} ${shader_headers}
    COMMENT "glslangValidator ${file_name}"
    VERBATIM)
  list(APPEND spv_files ${spv})
endforeach()

set(embedded_h ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.h)
set(embedded_cpp ${CMAKE_CURRENT_BINARY_DIR}/embedded_shaders.cpp)
add_custom_command(
  OUTPUT ${embedded_h} ${embedded_cpp}
  COMMAND ${CMAKE_COMMAND} -DOUT_H=${embedded_h} -DOUT_CPP=${embedded_cpp} "-DSPV_FILES=${spv_files}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_spirv.cmake
  DEPENDS ${spv_files} ${CMAKE_CURRENT_SOURCE_DIR}/embed_spirv.cmake
  COMMENT "Embedding SPIR-V"
  VERBATIM)

add_library(densehead_shaders STATIC ${embedded_cpp})
target_include_directories(densehead_shaders PUBLIC ${CMAKE_CURRENT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
