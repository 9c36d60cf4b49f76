include(GoogleTest)

# Footage that the CLI tests share, rendered once per test run by the fixture `footage`: 5 s,
# of which the tests read at most 80 frames or stop the program earlier, with 4 rays a pixel
# (a quarter of synth's default), which is all the detection of a clean board needs.
set(MARKERSERVO_TEST_FOOTAGE ${CMAKE_CURRENT_BINARY_DIR}/footage/axes_clean.avi)
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/footage)
add_test(NAME footage.axes_clean
         COMMAND markerservo_cli synth --scenario axes --lighting clean --frames 150 --supersample 2
                 -o ${MARKERSERVO_TEST_FOOTAGE} --truth ${CMAKE_CURRENT_BINARY_DIR}/footage/axes_clean.csv)
set_tests_properties(footage.axes_clean PROPERTIES FIXTURES_SETUP footage TIMEOUT 300 LABELS slow)

# What the tests share (tests/support/: scratch directories, file reading, error messages),
# included as "support/<name>.hpp".
add_library(markerservo_test_support INTERFACE)
target_include_directories(markerservo_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(markerservo_test_support INTERFACE GTest::gtest)

# One test program per library folder, mirroring src/. Options: LABELS (e.g. slow: the
# programs that render much footage or run the real program for seconds; more than about
# 5 s a test, measured with ctest on the release build), SLOW (gtest patterns, ':' between
# them, of the program's tests that are slow when the rest are not) and FIXTURES.
# Slow tests start first (COST): a fresh build has no timings yet, and the last minutes of a
# parallel run should not leave a core idle behind one of them.
# SETUP (a gtest pattern) with FIXTURE: those tests are the CTest fixture FIXTURE's setup,
# run once before the program's tests of the pattern USERS, which require it (each test is
# a process of its own: work they share, done once, is left in a file by the setup).
function(markerservo_test name)
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "SLOW;SETUP;USERS;FIXTURE" "LABELS;FIXTURES")
  add_executable(${name} ${arg_UNPARSED_ARGUMENTS})
  markerservo_unity(${name})
  # One precompiled header for every test program: test_core's, the first.
  if(name STREQUAL "test_core")
    markerservo_pch(test_core HEADERS <gtest/gtest.h>)
  else()
    markerservo_pch(${name} FROM test_core)
  endif()
  # libstdc++ first: GoogleTest's archive refers to std::string's members, which GCC 12 in
  # C++20 instantiates in every object. Found first in the library's archives, they would
  # pull in objects the test never calls, and with them every library those objects need.
  target_link_libraries(${name} PRIVATE stdc++)
  # fmt for all, though not all use it: its FMT_SHARED must be the same in every program that
  # shares the precompiled header.
  target_link_libraries(${name} PRIVATE markerservo::markerservo markerservo_test_support
                                        markerservo_warnings fmt::fmt
                                        GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    MARKERSERVO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MARKERSERVO_CLI="$<TARGET_FILE:markerservo_cli>"
    MARKERSERVO_TEST_FOOTAGE="${MARKERSERVO_TEST_FOOTAGE}")
  set(properties TIMEOUT 300)
  if(arg_FIXTURES)
    list(APPEND properties FIXTURES_REQUIRED "${arg_FIXTURES}")
  endif()
  set(fast ${properties})
  if(arg_LABELS)
    list(APPEND fast LABELS ${arg_LABELS})
  endif()
  set(slow_labels ${arg_LABELS})
  list(APPEND slow_labels slow)
  list(REMOVE_DUPLICATES slow_labels)
  set(slow ${properties} LABELS ${slow_labels} COST 100)
  if(arg_SETUP)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${arg_SETUP}"
                         PROPERTIES ${slow} FIXTURES_SETUP ${arg_FIXTURE})
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${arg_USERS}"
                         PROPERTIES ${slow} FIXTURES_REQUIRED ${arg_FIXTURE})
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${arg_SETUP}:${arg_USERS}"
                         PROPERTIES ${slow})
  elseif(arg_SLOW)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-${arg_SLOW}" PROPERTIES ${fast})
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "${arg_SLOW}" PROPERTIES ${slow})
  elseif("slow" IN_LIST arg_LABELS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${slow})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${fast})
  endif()
endfunction()

markerservo_test(test_core core/test_camera.cpp core/test_pose.cpp core/test_colour.cpp
                           core/test_enum_names.cpp core/test_camera_file.cpp
                           core/test_camera_calibration.cpp)
markerservo_test(test_config config/test_config.cpp config/test_config_melfa.cpp
                            config/test_config_edit.cpp config/test_config_aruco.cpp
                            config/test_config_apriltag.cpp)
markerservo_test(test_board_print board_print/test_board_print.cpp)
target_link_libraries(test_board_print PRIVATE PNG::PNG)
markerservo_test(test_synth synth/test_renderer.cpp synth/test_scenario.cpp synth/test_truth.cpp
                            synth/test_footage.cpp
                 SLOW "Footage.SameSeedSameBytesWhateverTheThreadCount:Renderer.AnyResolutionShowsTheSameScene")
markerservo_test(test_source source/test_frame_source.cpp source/test_camera_controls.cpp
                             source/test_stream_source.cpp)
markerservo_test(test_eval eval/test_detection_eval.cpp eval/test_plot.cpp eval/test_detection_run.cpp
                           eval/test_twist_eval.cpp eval/test_closed_loop.cpp
                           eval/test_sim_run.cpp eval/test_board_comparison.cpp)
markerservo_test(test_cli cli/test_cli.cpp cli/test_view_hooks.cpp cli/test_cli_calibrate_camera.cpp
                          ${PROJECT_SOURCE_DIR}/tools/markerservo/view_hooks.cpp LABELS slow)
target_include_directories(test_cli PRIVATE ${PROJECT_SOURCE_DIR}/tools/markerservo)
add_dependencies(test_cli markerservo_cli)
markerservo_test(test_cli_eval cli/test_cli_eval.cpp LABELS slow)
add_dependencies(test_cli_eval markerservo_cli)
markerservo_test(test_cli_run cli/test_cli_run.cpp LABELS slow FIXTURES footage)
add_dependencies(test_cli_run markerservo_cli)
markerservo_test(test_cli_view cli/test_cli_view.cpp LABELS slow FIXTURES footage)
add_dependencies(test_cli_view markerservo_cli)
markerservo_test(test_cli_summaries cli/test_cli_summaries.cpp LABELS slow)
add_dependencies(test_cli_summaries markerservo_cli)

# No layer of the library includes a header of a layer above it (src/CMakeLists.txt).
add_test(NAME layers.includes
         COMMAND ${CMAKE_COMMAND} -DLAYERS_FILE=${PROJECT_BINARY_DIR}/markerservo_layers.cmake
                 -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layers.cmake)

# Every C and C++ file is formatted as .clang-format says (scripts/check-format.sh --fix).
add_test(NAME format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format.sh)

# The installed package works for a program outside the project.
add_test(NAME package.install_and_consume
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/check_install.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} ${MARKERSERVO_SANITIZE})
set_tests_properties(package.install_and_consume PROPERTIES LABELS "package;slow" COST 100 TIMEOUT 300)
markerservo_test(test_detect detect/test_detector.cpp detect/test_aruco_detector.cpp
                            detect/test_apriltag_detector.cpp detect/test_apriltag_real_images.cpp
                            LABELS slow)
markerservo_test(test_classify classify/test_hsv.cpp classify/test_auto_range.cpp
                              classify/test_colour_lut.cpp classify/test_colour_adapter.cpp
                 SLOW "ColourAdapter.KeepsTheBlueMarkerWhenTheLightTurnsWarm")
markerservo_test(test_blobs blobs/test_run_blobs.cpp)
markerservo_test(test_markers markers/test_marker_finder.cpp)
markerservo_test(test_identity identity/test_board_match.cpp)
markerservo_test(test_view view/test_live_view.cpp)
markerservo_test(test_servo servo/test_interaction.cpp servo/test_control_law.cpp servo/test_centre_noise.cpp
                            servo/test_twist_shaping.cpp servo/test_servo_controller.cpp
                 SLOW "ServoController.AStillBoardOverRenderedFramesCommandsNothing")
markerservo_test(test_safety safety/test_safety_filter.cpp safety/test_control_loop.cpp
                             safety/test_latency_stats.cpp
                             safety/test_enabling_device.cpp)
target_link_libraries(test_safety PRIVATE PkgConfig::EVDEV)
markerservo_test(test_robot robot/test_arm_kinematics.cpp robot/test_sim_arm.cpp)
# The robot-side sinks, the space-mouse server against the real libspnav.
markerservo_test(test_sinks sinks/test_spnav_protocol.cpp sinks/test_spnav_server.cpp
                            sinks/test_udp_sink.cpp)
target_link_libraries(test_sinks PRIVATE markerservo_libspnav nlohmann_json::nlohmann_json)
target_compile_definitions(test_sinks PRIVATE MARKERSERVO_SPNAV_PRINT="$<TARGET_FILE:02_spnav_print>")
add_dependencies(test_sinks 02_spnav_print)

if(MARKERSERVO_DDS)
  # The DDS sink against a subscriber in another process, built from the tests' own IDL copy of
  # geometry_msgs/msg/TwistStamped (wire compatibility by names and layout, no shared code).
  idlc_generate(TARGET markerservo_test_ros2_idl
    FILES ${CMAKE_CURRENT_SOURCE_DIR}/sinks/idl/ros2_twist_stamped_copy.idl
    DEFAULT_EXTENSIBILITY final
    NO_TYPE_INFO)
  add_library(markerservo_test_ros2_types OBJECT)
  target_link_libraries(markerservo_test_ros2_types PRIVATE markerservo_test_ros2_idl
                        PUBLIC CycloneDDS::ddsc)
  target_include_directories(markerservo_test_ros2_types PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
  add_executable(dds_twist_listener sinks/dds_twist_listener.cpp)
  target_link_libraries(dds_twist_listener PRIVATE markerservo_test_ros2_types markerservo_warnings)
  markerservo_test(test_dds_sink sinks/test_dds_sink.cpp)
  target_link_libraries(test_dds_sink PRIVATE markerservo_test_ros2_types)
  target_compile_definitions(test_dds_sink PRIVATE
    MARKERSERVO_DDS_LISTENER="$<TARGET_FILE:dds_twist_listener>")
  add_dependencies(test_dds_sink dds_twist_listener)
endif()
# The MELFA speed cases share the twists of one rendered stretch of footage: the fixture
# melfa_twists renders it once and leaves them in footage/melfa_twists.txt.
markerservo_test(test_melfa sinks/test_melfa_packet.cpp sinks/test_melfa_sink.cpp
                            sinks/test_melfa_speed.cpp
                            robot/test_melfa_sim.cpp LABELS slow
                 SETUP "MelfaSpeedFootage.*" USERS "StandIn/MelfaSpeed.*" FIXTURE melfa_twists)
target_compile_definitions(test_melfa PRIVATE
  MARKERSERVO_MELFA_TWISTS="${CMAKE_CURRENT_BINARY_DIR}/footage/melfa_twists.txt")
add_dependencies(test_melfa markerservo_cli)
