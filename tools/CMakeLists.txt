add_executable(markerservo_cli
  markerservo/main.cpp
  markerservo/common.cpp
  markerservo/progress.cpp
  markerservo/cmd_board.cpp
  markerservo/cmd_synth.cpp
  markerservo/cmd_detect.cpp
  markerservo/cmd_eval.cpp
  markerservo/cmd_run.cpp
  markerservo/stop_signal.cpp
  markerservo/cmd_demo.cpp
  markerservo/cmd_melfa_sim.cpp
  markerservo/cmd_calibrate.cpp
  markerservo/detection_job.cpp
  markerservo/sink_factory.cpp
  markerservo/view_hooks.cpp
)
set_target_properties(markerservo_cli PROPERTIES OUTPUT_NAME markerservo)
markerservo_pch(markerservo_cli HEADERS <CLI/CLI.hpp>)
target_link_libraries(markerservo_cli PRIVATE markerservo::markerservo markerservo_warnings
                                              CLI11::CLI11 fmt::fmt)
if(MARKERSERVO_BUILD_BENCH)
  # `markerservo bench` needs the frame benchmark of bench/ (and its peers).
  target_sources(markerservo_cli PRIVATE markerservo/cmd_bench.cpp)
  target_link_libraries(markerservo_cli PRIVATE markerservo_bench nlohmann_json::nlohmann_json)
  target_compile_definitions(markerservo_cli PRIVATE MARKERSERVO_WITH_BENCH)
endif()
