# The library in layers, one CMake target each (docs/library.md, "Targets"). A target links
# only the ones below it, and tests/layers.cmake checks that no source includes a header of a
# higher layer (the folders of each layer are MARKERSERVO_LAYER_<name> below).
#
#   markerservo::report  evaluation, plots (cairo), board printing
#   markerservo::sim     synth, the simulated arm, melfa-sim, the closed loop
#   markerservo::sinks   space mouse, UDP, MELFA, DDS (MARKERSERVO_DDS)
#   markerservo::view    the live and calibration windows (highgui), above the core only
#   markerservo::core    frames to a safe twist: sources, detector, laws, shaping, safety

# Re-read on every change of the file: the program embeds it as its built-in default.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/config/default.yaml)
file(READ ${PROJECT_SOURCE_DIR}/config/default.yaml MARKERSERVO_DEFAULT_CONFIG)
configure_file(config/default_config_text.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/default_config_text.hpp @ONLY)

# The folders of include/markerservo/ and src/ that each layer owns ("." : the headers at the
# top, detector.hpp and servo_controller.hpp), and the layers each may include, itself first.
set(MARKERSERVO_LAYER_core . core config source classify blobs markers identity features servo
                           shaping safety kinematics)
set(MARKERSERVO_LAYER_sinks sinks)
set(MARKERSERVO_LAYER_sim synth robot sim)
set(MARKERSERVO_LAYER_report eval board_print)
set(MARKERSERVO_LAYER_view view)
set(MARKERSERVO_USES_core core)
set(MARKERSERVO_USES_sinks sinks core)
set(MARKERSERVO_USES_sim sim sinks core)
set(MARKERSERVO_USES_report report sim sinks core)
set(MARKERSERVO_USES_view view core)
set(MARKERSERVO_LAYERS core sinks sim report view)

# One layer's library: markerservo_<layer>, exported as markerservo::<layer>.
function(markerservo_layer layer)
  add_library(markerservo_${layer} ${ARGN})
  add_library(markerservo::${layer} ALIAS markerservo_${layer})
  set_target_properties(markerservo_${layer} PROPERTIES
    EXPORT_NAME ${layer} VERSION ${PROJECT_VERSION} SOVERSION 0 POSITION_INDEPENDENT_CODE ON)
  target_compile_features(markerservo_${layer} PUBLIC cxx_std_20)
  target_include_directories(markerservo_${layer}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
  target_link_libraries(markerservo_${layer} PRIVATE $<BUILD_INTERFACE:markerservo_warnings>)
  if(layer STREQUAL "core")
    markerservo_pch(markerservo_core)
  else()
    markerservo_pch(markerservo_${layer} FROM markerservo_core)
  endif()
  # Each source must lie in a folder of its layer.
  foreach(source IN LISTS ARGN)
    get_filename_component(folder ${source} DIRECTORY)
    if(folder STREQUAL "")
      set(folder .)
    endif()
    if(NOT folder IN_LIST MARKERSERVO_LAYER_${layer})
      message(FATAL_ERROR "src/${source}: the folder ${folder} is not markerservo_${layer}'s "
                          "(MARKERSERVO_LAYER_${layer} in src/CMakeLists.txt)")
    endif()
  endforeach()
endfunction()

markerservo_layer(core
  core/board.cpp
  core/camera.cpp
  core/camera_file.cpp
  core/apriltag_family.cpp
  core/aruco_dictionary.cpp
  core/camera_calibration.cpp
  core/colour.cpp
  core/pose.cpp
  core/sink_settings.cpp
  core/tag_codes.cpp
  config/config.cpp
  config/config_edit.cpp
  source/camera_controls.cpp
  source/frame_source.cpp
  source/stream_source.cpp
  classify/colour_adapter.cpp
  classify/colour_lut.cpp
  classify/hsv.cpp
  classify/hsv_threshold.cpp
  classify/auto_range.cpp
  blobs/contour_blobs.cpp
  blobs/run_blobs.cpp
  markers/marker_finder.cpp
  markers/apriltag_detector.cpp
  markers/aruco_detector.cpp
  markers/tag_detector.cpp
  identity/board_match.cpp
  features/point_features.cpp
  servo/interaction.cpp
  servo/control_law.cpp
  servo/centre_noise.cpp
  shaping/twist_shaping.cpp
  detector.cpp
  servo_controller.cpp
  safety/safety_filter.cpp
  safety/control_loop.cpp
  safety/latency_stats.cpp
  safety/enabling_device.cpp
  kinematics/arm_kinematics.cpp
)
target_include_directories(markerservo_core PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(markerservo_core
  PUBLIC Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio opencv_calib3d
  PRIVATE opencv_aruco apriltag::apriltag apriltag::apriltag-utils yaml-cpp fmt::fmt
          PkgConfig::EVDEV Threads::Threads)

markerservo_layer(sinks
  sinks/melfa_packet.cpp
  sinks/melfa_sink.cpp
  sinks/melfa_udp.cpp
  sinks/spnav_protocol.cpp
  sinks/spnav_server.cpp
  sinks/udp_sink.cpp
)
target_link_libraries(markerservo_sinks
  PUBLIC markerservo_core
  PRIVATE fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)
if(MARKERSERVO_DDS)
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
  target_sources(markerservo_sinks PRIVATE sinks/dds_sink.cpp
                                           $<TARGET_OBJECTS:markerservo_ros2_types>)
  set_source_files_properties(sinks/dds_sink.cpp PROPERTIES
    COMPILE_DEFINITIONS "${markerservo_dds_rename}"
    INCLUDE_DIRECTORIES ${CMAKE_CURRENT_BINARY_DIR})
  add_dependencies(markerservo_sinks markerservo_ros2_idl_generate)
  # MARKERSERVO_WITH_DDS: sinks/dds_sink.hpp's DdsSink is built (the program's `--sink dds`).
  target_compile_definitions(markerservo_sinks PUBLIC MARKERSERVO_WITH_DDS)
  target_link_libraries(markerservo_sinks PRIVATE CycloneDDS::ddsc)
endif()

markerservo_layer(sim
  synth/background.cpp
  synth/calibration_views.cpp
  synth/footage.cpp
  synth/hand.cpp
  synth/lighting.cpp
  synth/renderer.cpp
  synth/scenario.cpp
  synth/synth_source.cpp
  synth/truth.cpp
  robot/sim_arm.cpp
  robot/sim_arm_sink.cpp
  robot/melfa_sim.cpp
  sim/sim_run.cpp
  sim/closed_loop.cpp
)
if(MARKERSERVO_SANITIZE)
  # The renderer is where the sanitizer suite spends most of its time (every test footage is
  # rendered under it); -O2 halves that at the cost of a few seconds of building.
  set_source_files_properties(synth/background.cpp synth/hand.cpp synth/lighting.cpp
                              synth/renderer.cpp synth/calibration_views.cpp
                              PROPERTIES COMPILE_OPTIONS -O2)
endif()
target_link_libraries(markerservo_sim
  PUBLIC markerservo_sinks markerservo_core nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt Threads::Threads)

markerservo_layer(report
  eval/board_comparison.cpp
  eval/detection_csv.cpp
  eval/detection_eval.cpp
  eval/detection_run.cpp
  eval/melfa_path_plot.cpp
  eval/plot.cpp
  eval/tool_path.cpp
  eval/twist_csv.cpp
  eval/twist_eval.cpp
  board_print/board_print.cpp
)
target_link_libraries(markerservo_report
  PUBLIC markerservo_sim markerservo_core nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt PkgConfig::CAIRO PNG::PNG)

markerservo_layer(view
  view/live_view.cpp
  view/overlay.cpp
)
target_link_libraries(markerservo_view
  PUBLIC markerservo_core opencv_core opencv_imgproc
  PRIVATE opencv_highgui fmt::fmt)

# Everything, for a program that wants it all (the tests, the benchmarks, the examples).
add_library(markerservo INTERFACE)
add_library(markerservo::markerservo ALIAS markerservo)
target_link_libraries(markerservo INTERFACE markerservo_core markerservo_sinks markerservo_sim
                                            markerservo_report markerservo_view)

# Read by tests/layers.cmake (the include check) at test time.
set(layers_file "")
foreach(layer IN LISTS MARKERSERVO_LAYERS)
  string(APPEND layers_file "set(MARKERSERVO_LAYER_${layer} \"${MARKERSERVO_LAYER_${layer}}\")\n"
                            "set(MARKERSERVO_USES_${layer} \"${MARKERSERVO_USES_${layer}}\")\n")
endforeach()
string(APPEND layers_file "set(MARKERSERVO_LAYERS \"${MARKERSERVO_LAYERS}\")\n")
file(CONFIGURE OUTPUT ${PROJECT_BINARY_DIR}/markerservo_layers.cmake CONTENT "${layers_file}")
