# What makes a fresh build quicker (CI builds the whole tree on two cores).
#
# Precompiled headers: the third-party and standard headers that nearly every source parses
# (OpenCV, Eigen, fmt, GoogleTest), compiled once per group of targets that share flags
# instead of once per source. Parsing them is about half of a test source's compile time.
# Only headers that do not change with the project's own code: a change to a markerservo
# header rebuilds what includes it, not the precompiled header.
#
# Three groups, since a precompiled header serves only sources compiled with the same
# code-generation flags: the library's layers (position-independent), the program, and the
# tests. A target of a group reuses the first one's header.
option(MARKERSERVO_PCH "Precompile the third-party headers (quicker builds)" ON)

set(MARKERSERVO_PCH_COMMON
  <algorithm> <array> <chrono> <cmath> <cstdint> <filesystem> <functional> <memory>
  <optional> <string> <string_view> <vector>
  <Eigen/Core> <Eigen/Geometry> <opencv2/core.hpp> <opencv2/imgproc.hpp> <fmt/format.h>)

# markerservo_pch(<target> [FROM <owner>] [HEADERS <extra>...]): gives <target> the common
# precompiled header plus <extra>, or, with FROM, reuses <owner>'s.
function(markerservo_pch target)
  if(NOT MARKERSERVO_PCH)
    return()
  endif()
  cmake_parse_arguments(PARSE_ARGV 1 arg "" "FROM" "HEADERS")
  if(arg_FROM)
    target_precompile_headers(${target} REUSE_FROM ${arg_FROM})
  else()
    target_precompile_headers(${target} PRIVATE ${MARKERSERVO_PCH_COMMON} ${arg_HEADERS})
  endif()
endfunction()

# Unity builds of the test programs: each program's sources compiled as one, so the headers
# and the templates they instantiate (Eigen's, OpenCV's, GoogleTest's) are compiled once per
# program instead of once per source. A test source's file-scope names must then be its own
# (shared helpers live in tests/support/). The library is not built this way: its sources are
# edited one at a time, and a unity build recompiles the whole program for each.
option(MARKERSERVO_UNITY_TESTS "Compile each test program as one source (quicker fresh builds)" ON)

function(markerservo_unity target)
  if(MARKERSERVO_UNITY_TESTS)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 0)
  endif()
endfunction()
