# The densehead program: main, one file per subcommand (each registers itself), progress and reports.
file(GLOB player_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(densehead ${player_sources})
target_include_directories(densehead PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(densehead PRIVATE offline engine CLI11::CLI11)
target_compile_definitions(densehead PRIVATE DENSEHEAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             DENSEHEAD_VERSION="${PROJECT_VERSION}")
dh_warnings(densehead)
