# Compiler warnings and sanitizers, applied through an interface target so that
# third-party code is not affected.
add_library(markerservo_warnings INTERFACE)
target_compile_options(markerservo_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
  $<$<BOOL:${MARKERSERVO_WERROR}>:-Werror>)

if(MARKERSERVO_SANITIZE)
  # GCC 12 reports false -Wmaybe-uninitialized in <regex> (std::function) under ASan; with
  # -Werror that breaks the build, so that one warning is off in the sanitizer build.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(markerservo_warnings INTERFACE -Wno-maybe-uninitialized)
  endif()
  # Optimising instrumented code costs five times what it costs plain code. -Og with line
  # tables builds as fast as -O0 (a third of -O2 -g), yet inlines Eigen's small functions,
  # without which Eigen code runs ten times slower; reports still name the file and line.
  set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-Og -g1 -DNDEBUG")
  # Every check of UndefinedBehaviorSanitizer but three:
  # - null and alignment check `this` and every reference at each member call. In Eigen code
  #   that halves the speed of the renderer, where the suite spends most of its time, and
  #   AddressSanitizer reports a null or wild access anyway.
  # - vptr checks the dynamic type at each virtual call; it costs a third of the compile
  #   time, and the polymorphic objects (sources, sinks, detectors) are owned by unique_ptr
  #   and never cast down.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=null,alignment,vptr
                      -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  # Tests that render much footage render less of it under the sanitizers (10x slower).
  add_compile_definitions(MARKERSERVO_SANITIZED=1)
  # GCC leaves out Debian's default --as-needed when it links a sanitizer runtime. Without
  # it every program loads every library its layers name (270 with OpenCV's highgui and
  # videoio), which costs each test process half a second.
  add_link_options(-fsanitize=address,undefined -Wl,--as-needed)
endif()
