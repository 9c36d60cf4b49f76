# Every dependency comes from Debian's packages; scripts/setup.sh names them.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio highgui calib3d)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)
# ROS 2 interoperability (sinks/dds_sink): Cyclone DDS and its IDL compiler idlc
# (cyclonedds-dev, cyclonedds-tools). idlc writes C, hence the C compiler.
enable_language(C)
find_package(CycloneDDS 0.10 REQUIRED)
if(MARKERSERVO_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(MARKERSERVO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  # The bench's peers, for bench/ only: not in the library's link interface or package config.
  find_package(apriltag 3 REQUIRED)
  # ArUco is opencv_contrib's; found in a function so that OpenCV_LIBS keeps the library's list.
  function(markerservo_find_aruco)
    find_package(OpenCV 4 REQUIRED COMPONENTS aruco)
    set(MARKERSERVO_ARUCO_LIBS ${OpenCV_LIBS} PARENT_SCOPE)
  endfunction()
  markerservo_find_aruco()
endif()
