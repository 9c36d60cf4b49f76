add_executable(melfa_loopback melfa_loopback.cpp)
target_link_libraries(melfa_loopback PRIVATE markerservo::markerservo markerservo_warnings fmt::fmt)
