# Numbered examples of the README and docs/.
add_executable(01_udp_receiver 01_udp_receiver.cpp)
target_link_libraries(01_udp_receiver PRIVATE markerservo::markerservo markerservo_warnings)
if(SPNAV_FOUND)
  # An ordinary libspnav program, without markerservo: what the space-mouse server serves.
  add_executable(02_spnav_print 02_spnav_print.cpp)
  target_link_libraries(02_spnav_print PRIVATE markerservo_libspnav markerservo_warnings)
endif()
# The controller: frames in, twists out.
add_executable(03_controller 03_controller.cpp)
target_link_libraries(03_controller PRIVATE markerservo::markerservo markerservo_warnings)
add_executable(melfa_loopback melfa_loopback.cpp)
target_link_libraries(melfa_loopback PRIVATE markerservo::markerservo markerservo_warnings fmt::fmt)
