# libFuzzer targets: only with clang and -DMARKERSERVO_FUZZ=ON (scripts/fuzz.sh).
foreach(target fuzz_detector fuzz_spnav_protocol fuzz_twist_datagram)
  add_executable(${target} ${target}.cpp)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${target} PRIVATE markerservo::markerservo)
endforeach()
