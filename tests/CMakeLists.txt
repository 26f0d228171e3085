# One doctest executable per source area (tests/<area>/*.cpp), each registered with CTest test by test.
include(doctest)

function(dh_test_area area)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(NOT sources)
    return()
  endif()
  # doctest_discover_tests hands names to CTest as a list: a ';' in a name splits it into tests that run nothing.
  foreach(source ${sources})
    file(STRINGS ${source} semicolon_names REGEX "TEST_CASE\\(\"[^\"]*;")
    if(semicolon_names)
      message(FATAL_ERROR "${source}: a TEST_CASE name contains ';' (CTest would split it and run nothing)")
    endif()
  endforeach()
  add_executable(test_${area} ${CMAKE_CURRENT_SOURCE_DIR}/doctest_main.cpp ${sources})
  target_link_libraries(test_${area} PRIVATE doctest::doctest ${ARGN})
  target_include_directories(test_${area} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(test_${area} PRIVATE
    DENSEHEAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DENSEHEAD_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    DENSEHEAD_BINARY="$<TARGET_FILE:densehead>"
    DENSEHEAD_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")
  add_dependencies(test_${area} densehead)
  dh_warnings(test_${area})
  doctest_discover_tests(test_${area} TEST_PREFIX "${area}: " WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                         PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_CURRENT_BINARY_DIR}")
endfunction()

dh_test_area(common offline_common)
dh_test_area(formats offline_formats)
dh_test_area(synth offline_synth)
dh_test_area(sparse offline_sparse offline_synth)
dh_test_area(dense offline_dense offline_synth)
dh_test_area(player offline)
dh_test_area(engine engine offline_formats)

if(DENSEHEAD_BENCHMARKS)
  add_subdirectory(bench)
endif()
