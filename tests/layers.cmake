# The layer check (ctest -R layers): every header and source of the library includes only
# headers of its own layer and of the layers below it. The table is src/CMakeLists.txt's
# MARKERSERVO_LAYER_<layer> (its folders) and MARKERSERVO_USES_<layer> (what it may include),
# written to LAYERS_FILE at configure time.
# Usage: cmake -DLAYERS_FILE=build/markerservo_layers.cmake -DSOURCE_DIR=. -P tests/layers.cmake
cmake_minimum_required(VERSION 3.22)
include(${LAYERS_FILE})

foreach(layer IN LISTS MARKERSERVO_LAYERS)
  foreach(folder IN LISTS MARKERSERVO_LAYER_${layer})
    set(layer_of_${folder} ${layer})
  endforeach()
endforeach()

set(errors "")
set(checked 0)
# Every folder of the library belongs to a layer, so a new one cannot escape the check.
foreach(root include/markerservo src)
  file(GLOB entries LIST_DIRECTORIES true RELATIVE ${SOURCE_DIR}/${root} ${SOURCE_DIR}/${root}/*)
  foreach(entry IN LISTS entries)
    if(IS_DIRECTORY ${SOURCE_DIR}/${root}/${entry} AND NOT DEFINED layer_of_${entry})
      list(APPEND errors "${root}/${entry}/: a folder of no layer (src/CMakeLists.txt)")
    endif()
  endforeach()
endforeach()

foreach(layer IN LISTS MARKERSERVO_LAYERS)
  foreach(folder IN LISTS MARKERSERVO_LAYER_${layer})
    file(GLOB files ${SOURCE_DIR}/include/markerservo/${folder}/*.hpp
                    ${SOURCE_DIR}/src/${folder}/*.cpp ${SOURCE_DIR}/src/${folder}/*.hpp)
    foreach(file IN LISTS files)
      math(EXPR checked "${checked} + 1")
      file(RELATIVE_PATH name ${SOURCE_DIR} ${file})
      file(STRINGS ${file} includes REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
      foreach(line IN LISTS includes)
        string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]*)\".*" "\\1" header "${line}")
        # "markerservo/<folder>/x.hpp", "markerservo/x.hpp" (the top: "."), or in src/ a
        # private header of another folder, "../<folder>/x.hpp".
        if(header MATCHES "^markerservo/([^/]+)/")
          set(target ${CMAKE_MATCH_1})
        elseif(header MATCHES "^markerservo/[^/]+$")
          set(target .)
        elseif(header MATCHES "^\\.\\./([^/]+)/")
          set(target ${CMAKE_MATCH_1})
        else()
          continue()  # the folder's own private header, or a generated one
        endif()
        if(NOT DEFINED layer_of_${target})
          list(APPEND errors "${name}: includes ${header}, of no layer")
        elseif(NOT "${layer_of_${target}}" IN_LIST MARKERSERVO_USES_${layer})
          list(JOIN MARKERSERVO_USES_${layer} ", " allowed)
          string(CONCAT error "${name}: markerservo::${layer} includes ${header} of "
                              "markerservo::${layer_of_${target}} (it may include ${allowed})")
          list(APPEND errors "${error}")
        endif()
      endforeach()
    endforeach()
  endforeach()
endforeach()

if(checked EQUAL 0)
  message(FATAL_ERROR "layers: no file checked under ${SOURCE_DIR}")
endif()
if(errors)
  list(JOIN errors "\n  " text)
  message(FATAL_ERROR "layers: an include across the layers:\n  ${text}")
endif()
message(STATUS "layers: ${checked} files, each includes only its own and lower layers")
