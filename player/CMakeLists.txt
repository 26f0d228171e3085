# The densehead program: main, one file per subcommand (each registers itself), progress and reports.
# The playback pieces the window player uses (transport clock, WAV playback through SDL2) and the player's
# window-free state and script are a library of their own, so that tests/player links them without the
# program's main.
set(playback_sources ${CMAKE_CURRENT_SOURCE_DIR}/playback_clock.cpp ${CMAKE_CURRENT_SOURCE_DIR}/audio_playback.cpp
                     ${CMAKE_CURRENT_SOURCE_DIR}/play_session.cpp ${CMAKE_CURRENT_SOURCE_DIR}/play_script.cpp
                     ${CMAKE_CURRENT_SOURCE_DIR}/track_comparison.cpp)
add_library(player_playback STATIC ${playback_sources})
target_include_directories(player_playback PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(player_playback PUBLIC offline_common offline_formats offline_track engine SDL2::SDL2)
dh_warnings(player_playback)

# Dear ImGui 1.86 (Debian's static libimgui.a, with its GLFW and Vulkan backends) for the window player.
pkg_check_modules(imgui REQUIRED IMPORTED_TARGET imgui)

file(GLOB player_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM player_sources ${playback_sources})
add_executable(densehead ${player_sources})
target_include_directories(densehead PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(densehead PRIVATE offline engine player_playback PkgConfig::imgui glfw CLI11::CLI11)
target_compile_definitions(densehead PRIVATE DENSEHEAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             DENSEHEAD_VERSION="${PROJECT_VERSION}")
dh_warnings(densehead)
