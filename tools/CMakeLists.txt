add_executable(markerservo_cli
  markerservo/main.cpp
  markerservo/common.cpp
  markerservo/cmd_board.cpp
  markerservo/cmd_synth.cpp
)
set_target_properties(markerservo_cli PROPERTIES OUTPUT_NAME markerservo)
target_link_libraries(markerservo_cli PRIVATE markerservo::markerservo markerservo_warnings
                                              CLI11::CLI11 fmt::fmt)
