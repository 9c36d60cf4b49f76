# libFuzzer targets: only with clang and -DMARKERSERVO_FUZZ=ON (scripts/fuzz.sh).
foreach(target fuzz_detector fuzz_spnav_protocol fuzz_spnav_server fuzz_twist_datagram
               fuzz_config)
  add_executable(${target} ${target}.cpp)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${target} PRIVATE markerservo::markerservo)
endforeach()
# The MXT packet decoder alone: only its own source, so it builds in seconds.
add_executable(fuzz_melfa_packet fuzz_melfa_packet.cpp ${PROJECT_SOURCE_DIR}/src/sinks/melfa_packet.cpp)
target_compile_options(fuzz_melfa_packet PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_melfa_packet PRIVATE -fsanitize=fuzzer)
target_include_directories(fuzz_melfa_packet PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(fuzz_melfa_packet PRIVATE Eigen3::Eigen fmt::fmt)
