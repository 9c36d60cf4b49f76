# Benchmarks: programs that print figures, run on demand; not tests.
#
# markerservo_bench: the frame benchmark behind `markerservo bench` (the harness and the
# contenders, including the peers OpenCV ArUco and AprilTag 3). A static library of its own,
# not installed.
add_library(markerservo_bench STATIC
  src/harness.cpp
  src/contenders.cpp
  src/latency_bench.cpp
)
target_include_directories(markerservo_bench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(markerservo_bench
  PUBLIC markerservo::markerservo
  PRIVATE markerservo_warnings opencv_aruco apriltag::apriltag fmt::fmt)

# Per-pixel colour classification on one 640x480 frame, one core (Google Benchmark).
add_executable(bench_classify bench_classify.cpp)
target_link_libraries(bench_classify PRIVATE markerservo::markerservo markerservo_warnings
                                             benchmark::benchmark)
