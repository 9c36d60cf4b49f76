# The library, one folder per pipeline stage (see README.md, "Layout").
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
  blobs/contour_blobs.cpp
  blobs/run_blobs.cpp
  markers/marker_finder.cpp
  controller/board_match.cpp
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
  robot/arm_kinematics.cpp
  robot/sim_arm.cpp
  robot/sim_arm_sink.cpp
  robot/melfa_sim.cpp
  sinks/melfa_packet.cpp
  sinks/melfa_sink.cpp
  sinks/melfa_udp.cpp
  eval/detection_csv.cpp
  eval/detection_eval.cpp
  eval/detection_run.cpp
  eval/overlay.cpp
  eval/plot.cpp
  eval/twist_csv.cpp
  eval/twist_eval.cpp
  eval/closed_loop.cpp
)
add_library(markerservo::markerservo ALIAS markerservo)
target_compile_features(markerservo PUBLIC cxx_std_20)
target_include_directories(markerservo
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(markerservo
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:markerservo_warnings> yaml-cpp fmt::fmt PkgConfig::CAIRO PNG::PNG Threads::Threads)
set_target_properties(markerservo PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0
                                             POSITION_INDEPENDENT_CODE ON)
