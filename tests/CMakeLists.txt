# One doctest executable per source area (tests/<area>/*.cpp), each registered with CTest test by test.
# A file whose first line is `// ctest: one-process` is registered as ONE CTest test instead (all its cases in
# one process; `// ctest: one-process, release-only` also labels it release_only, see below), so that a
# static fixture its cases share (a synthesized sample, a model build) is computed once; files marked
# `// ctest: one-process, group=NAME` run together as one test "AREA: NAME (all cases, one process)" (test
# files named for what they test that share one fixture);
# the long single-case tests carry the same mark so that they are scheduled first (COST below).
include(doctest)

# doctest's runner (main and the framework itself) compiled once and shared by every test executable.
add_library(doctest_main STATIC doctest_main.cpp)
target_link_libraries(doctest_main PUBLIC doctest::doctest)

# Test helpers that a benchmark uses too: compiled once, as a library, and left out of their area's glob.
add_library(test_synthetic_capture STATIC sparse/synthetic_capture.cpp)
target_link_libraries(test_synthetic_capture PUBLIC offline_common)
target_include_directories(test_synthetic_capture PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
dh_warnings(test_synthetic_capture)
set(support_sources ${CMAKE_CURRENT_SOURCE_DIR}/sparse/synthetic_capture.cpp)

function(dh_test_area area)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  list(REMOVE_ITEM sources ${support_sources})
  if(NOT sources)
    return()
  endif()
  # doctest_discover_tests hands names to CTest as a list: a ';' in a name splits it into tests that run
  # nothing, and an unmatched '[' or ']' (CMake's list brackets) swallows the names after it.
  set(one_process_files)
  set(one_process_entries)  # a file name, or a group name; files_of_<entry> lists its files
  set(release_only_files)
  foreach(source ${sources})
    file(STRINGS ${source} bad_names REGEX "TEST_CASE\\(\"[^\"]*[];[]" ENCODING UTF-8)
    if(bad_names)
      message(FATAL_ERROR "${source}: a TEST_CASE name contains ';', '[' or ']' (CTest would run the wrong tests)")
    endif()
    file(STRINGS ${source} first_line LIMIT_COUNT 1)
    if(first_line MATCHES "^// ctest: one-process")
      get_filename_component(file_name ${source} NAME)
      list(APPEND one_process_files ${file_name})
      set(entry ${file_name})
      if(first_line MATCHES "group=([A-Za-z0-9_-]+)")
        set(entry ${CMAKE_MATCH_1})
      endif()
      if(NOT entry IN_LIST one_process_entries)
        list(APPEND one_process_entries ${entry})
        set(files_of_${entry})
      endif()
      list(APPEND files_of_${entry} ${file_name})
      if(first_line MATCHES "release-only")
        list(APPEND release_only_files ${entry})
      endif()
    endif()
  endforeach()
  add_executable(test_${area} ${sources})
  target_link_libraries(test_${area} PRIVATE doctest_main ${ARGN})
  target_include_directories(test_${area} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(test_${area} PRIVATE
    DENSEHEAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DENSEHEAD_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data"
    DENSEHEAD_BINARY="$<TARGET_FILE:densehead>"
    DENSEHEAD_TEST_OUTPUT_DIR="${CMAKE_CURRENT_BINARY_DIR}/output")
  add_dependencies(test_${area} densehead)
  dh_warnings(test_${area})
  # The discovery script turns TEST_SPEC into `--test-case=<first> <rest...>`: the rest is free for doctest's
  # source-file filter, which keeps the one-process files' cases out of the per-case tests.
  set(spec)
  if(one_process_files)
    list(TRANSFORM one_process_files PREPEND "*" OUTPUT_VARIABLE patterns)
    list(JOIN patterns "," patterns)
    set(spec "*" "--source-file-exclude=${patterns}")
  endif()
  doctest_discover_tests(test_${area} TEST_PREFIX "${area}: " WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                         TEST_SPEC ${spec}
                         PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_CURRENT_BINARY_DIR}")
  foreach(file_name ${one_process_entries})
    list(TRANSFORM files_of_${file_name} PREPEND "*" OUTPUT_VARIABLE patterns)
    list(JOIN patterns "," patterns)
    add_test(NAME "${area}: ${file_name} (all cases, one process)"
             COMMAND test_${area} "--source-file=${patterns}" WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    # These are the long tests (a shared sample or model build): a high COST makes `ctest -j` start them
    # first, so that they do not run alone at the end while the other cores idle (a fresh clone has no
    # timing history for CTest to order by).
    set_tests_properties("${area}: ${file_name} (all cases, one process)"
                         PROPERTIES ENVIRONMENT "XDG_RUNTIME_DIR=${CMAKE_CURRENT_BINARY_DIR}" COST 1000)
    # `// ctest: one-process, release-only`: a long numerical validation whose code the shorter tests also
    # run; tools/test.sh runs it in the Release pass only (ctest -LE release_only under the sanitizers).
    if(file_name IN_LIST release_only_files)
      set_tests_properties("${area}: ${file_name} (all cases, one process)" PROPERTIES LABELS release_only)
    endif()
  endforeach()
endfunction()

dh_test_area(common offline_common)
dh_test_area(formats offline_formats offline_synth)
dh_test_area(synth offline_synth)
dh_test_area(sparse offline_sparse offline_synth test_synthetic_capture)
dh_test_area(dense offline_dense offline_synth)
dh_test_area(track offline_track offline_synth offline_dense offline_speech test_synthetic_capture)
dh_test_area(player offline player_playback)
dh_test_area(engine engine offline_formats)
dh_test_area(head engine offline_dense offline_synth offline_formats)

add_subdirectory(fuzz)

if(DENSEHEAD_BENCHMARKS)
  add_subdirectory(bench)
endif()
