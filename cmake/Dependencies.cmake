# Every dependency comes from Debian's packages; scripts/setup.sh names them. aruco is
# opencv_contrib's (libopencv-contrib-dev): the core's ChArUco calibration target.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio highgui calib3d aruco)
# libapriltag (libapriltag-dev): the apriltag boards' detector and the tags' drawing, a private
# dependency of the core; its libraries are shared, so the package config finds them again.
find_package(apriltag 3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# libevdev (libevdev-dev): the enabling device (safety/enabling_device), key names and reading
# a foot pedal or a gamepad button.
pkg_check_modules(EVDEV REQUIRED IMPORTED_TARGET libevdev)
find_package(PNG REQUIRED)
find_package(Threads REQUIRED)
# libspnav (libspnav-dev): the real client library of the space-mouse protocol, for the
# libspnav example and the space-mouse tests; the library itself speaks the protocol alone.
pkg_check_modules(SPNAV QUIET IMPORTED_TARGET spnav)
add_library(markerservo_libspnav INTERFACE)
if(SPNAV_FOUND)
  target_link_libraries(markerservo_libspnav INTERFACE PkgConfig::SPNAV)
else()
  find_library(SPNAV_LIBRARY spnav)
  find_path(SPNAV_INCLUDE_DIR spnav.h)
  if(SPNAV_LIBRARY AND SPNAV_INCLUDE_DIR)
    set(SPNAV_FOUND TRUE)
    target_link_libraries(markerservo_libspnav INTERFACE ${SPNAV_LIBRARY})
    target_include_directories(markerservo_libspnav INTERFACE ${SPNAV_INCLUDE_DIR})
  endif()
endif()
# ROS 2 interoperability (sinks/dds_sink): Cyclone DDS and its IDL compiler idlc
# (cyclonedds-dev, cyclonedds-tools). idlc writes C, hence the C compiler. On when Cyclone is
# found; -DMARKERSERVO_DDS=OFF builds without the DDS sink (and without its tests).
enable_language(C)
find_package(CycloneDDS 0.10 QUIET)
option(MARKERSERVO_DDS "Build the DDS (ROS 2) sink, with Cyclone DDS" ${CycloneDDS_FOUND})
if(MARKERSERVO_DDS)
  find_package(CycloneDDS 0.10 REQUIRED)
endif()
if(MARKERSERVO_BUILD_TESTS)
  find_package(GTest REQUIRED)
  if(NOT SPNAV_FOUND)
    message(FATAL_ERROR "libspnav not found: install libspnav-dev (scripts/setup.sh does)")
  endif()
endif()
if(MARKERSERVO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
