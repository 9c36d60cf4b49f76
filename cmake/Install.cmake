include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

install(TARGETS markerservo_core markerservo_sinks markerservo_sim markerservo_report
                markerservo_view markerservo EXPORT markerservoTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS markerservo_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/markerservo DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY config/ DESTINATION ${CMAKE_INSTALL_DATADIR}/markerservo)

set(config_dir ${CMAKE_INSTALL_LIBDIR}/cmake/markerservo)
install(EXPORT markerservoTargets NAMESPACE markerservo:: DESTINATION ${config_dir})
configure_package_config_file(cmake/markerservoConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/markerservoConfig.cmake INSTALL_DESTINATION ${config_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/markerservoConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/markerservoConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/markerservoConfigVersion.cmake
        DESTINATION ${config_dir})
