# The library, one folder per pipeline stage (see README.md, "Layout").
file(READ ${PROJECT_SOURCE_DIR}/config/default.yaml MARKERSERVO_DEFAULT_CONFIG)
configure_file(config/default_config_text.hpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/default_config_text.hpp @ONLY)

add_library(markerservo
  core/board.cpp
  core/camera.cpp
  core/colour.cpp
  core/pose.cpp
  config/config.cpp
  board_print/board_print.cpp
  synth/background.cpp
  synth/footage.cpp
  synth/hand.cpp
  synth/lighting.cpp
  synth/renderer.cpp
  synth/scenario.cpp
  synth/truth.cpp
)
add_library(markerservo::markerservo ALIAS markerservo)
target_compile_features(markerservo PUBLIC cxx_std_20)
target_include_directories(markerservo
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(markerservo
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE $<BUILD_INTERFACE:markerservo_warnings> yaml-cpp fmt::fmt PkgConfig::CAIRO PNG::PNG Threads::Threads)
set_target_properties(markerservo PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION 0
                                             POSITION_INDEPENDENT_CODE ON)
