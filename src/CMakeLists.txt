# The library, one folder per pipeline stage (see docs/library.md, "Layout").
# Re-read on every change of the file: the program embeds it as its built-in default.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/default.yaml)
file(READ ${PROJECT_SOURCE_DIR}/config/default.yaml MARKERSERVO_DEFAULT_CONFIG)
configure_file(config/default_config_text.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/default_config_text.hpp @ONLY)

add_library(markerservo
  core/board.cpp
  core/camera.cpp
  core/colour.cpp
  core/pose.cpp
  config/config.cpp
  classify/colour_lut.cpp
  classify/hsv.cpp
  classify/hsv_threshold.cpp
  classify/auto_range.cpp
  config/config_edit.cpp
  view/live_view.cpp
  blobs/contour_blobs.cpp
  blobs/run_blobs.cpp
  markers/marker_finder.cpp
  identity/board_match.cpp
  features/point_features.cpp
  servo/interaction.cpp
  servo/control_law.cpp
  shaping/twist_shaping.cpp
  detector.cpp
  servo_controller.cpp
  board_print/board_print.cpp
  synth/background.cpp
  synth/footage.cpp
  synth/hand.cpp
  synth/lighting.cpp
  synth/renderer.cpp
  synth/scenario.cpp
  synth/truth.cpp
  source/frame_source.cpp
  safety/safety_filter.cpp
  safety/control_loop.cpp
  safety/enabling_device.cpp
  kinematics/arm_kinematics.cpp
  robot/sim_arm.cpp
  robot/sim_arm_sink.cpp
  sinks/dds_sink.cpp
  robot/melfa_sim.cpp
  sinks/melfa_packet.cpp
  sinks/melfa_sink.cpp
  sinks/melfa_udp.cpp
  eval/detection_csv.cpp
  eval/detection_eval.cpp
  eval/detection_run.cpp
  view/overlay.cpp
  eval/plot.cpp
  eval/tool_path.cpp
  sim/sim_run.cpp
  eval/twist_csv.cpp
  eval/twist_eval.cpp
  sim/closed_loop.cpp
  sinks/spnav_protocol.cpp
  sinks/spnav_server.cpp
  sinks/udp_sink.cpp
)
add_library(markerservo::markerservo ALIAS markerservo)
if(MARKERSERVO_SANITIZE)
  # The renderer is where the sanitizer suite spends most of its time (every test footage is
  # rendered under it); -O2 halves that at the cost of a few seconds of building.
  set_source_files_properties(synth/background.cpp synth/hand.cpp synth/lighting.cpp
                              synth/renderer.cpp PROPERTIES COMPILE_OPTIONS -O2)
endif()
target_compile_features(markerservo PUBLIC cxx_std_20)
target_include_directories(markerservo
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(markerservo
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:markerservo_warnings> yaml-cpp fmt::fmt PkgConfig::CAIRO PkgConfig::EVDEV PNG::PNG
          Threads::Threads)

# geometry_msgs/msg/TwistStamped for the DDS sink: idlc writes geometry_msgs/TwistStamped.{c,h}
# here. Plain CDR only (@final), no XTypes type information (as rmw_cyclonedds). The topic
# descriptor, the only symbol, is renamed so that a program linking markerservo can have its
# own idlc copy of the type (the tests' subscriber does).
idlc_generate(TARGET markerservo_ros2_idl
  FILES ${PROJECT_SOURCE_DIR}/idl/geometry_msgs/TwistStamped.idl
  BASE_DIR ${PROJECT_SOURCE_DIR}/idl
  DEFAULT_EXTENSIBILITY final
  NO_TYPE_INFO)
set(markerservo_dds_rename
    geometry_msgs_msg_dds__TwistStamped__desc=markerservo_ros2_TwistStamped_desc)
add_library(markerservo_ros2_types OBJECT)
target_link_libraries(markerservo_ros2_types PRIVATE markerservo_ros2_idl CycloneDDS::ddsc)
target_compile_definitions(markerservo_ros2_types PRIVATE ${markerservo_dds_rename})
set_target_properties(markerservo_ros2_types PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_sources(markerservo PRIVATE $<TARGET_OBJECTS:markerservo_ros2_types>)
set_source_files_properties(sinks/dds_sink.cpp PROPERTIES
  COMPILE_DEFINITIONS "${markerservo_dds_rename}"
  INCLUDE_DIRECTORIES ${CMAKE_CURRENT_BINARY_DIR})
add_dependencies(markerservo markerservo_ros2_idl_generate)
target_link_libraries(markerservo PRIVATE CycloneDDS::ddsc)

set_target_properties(markerservo PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0
                                             POSITION_INDEPENDENT_CODE ON)
