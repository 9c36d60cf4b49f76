# libFuzzer targets: only with clang and -DMARKERSERVO_FUZZ=ON (scripts/fuzz.sh).
add_executable(fuzz_detector fuzz_detector.cpp)
target_compile_options(fuzz_detector PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_detector PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_detector PRIVATE markerservo::markerservo)
