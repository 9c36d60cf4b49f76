# Numbered examples, one per README section.
if(SPNAV_FOUND)
  # An ordinary libspnav program, without markerservo: what the space-mouse server serves.
  add_executable(02_spnav_print 02_spnav_print.cpp)
  target_link_libraries(02_spnav_print PRIVATE markerservo_libspnav markerservo_warnings)
endif()
