# A program outside the project that uses the installed package, as a user's would.
cmake_minimum_required(VERSION 3.22)
project(markerservo_consumer LANGUAGES CXX)
find_package(markerservo 0.1 REQUIRED)
add_executable(consumer main.cpp)
# The core alone: a robot program needs no renderer, plots, windows or DDS.
target_link_libraries(consumer PRIVATE markerservo::core)
