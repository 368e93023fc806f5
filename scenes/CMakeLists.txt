# Embeds the bundled scenes and traces, so the program needs no files beside it:
# pcvr::scenes::find("traces/demo_look.json").
file(GLOB _files CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     ${CMAKE_CURRENT_SOURCE_DIR}/*.json ${CMAKE_CURRENT_SOURCE_DIR}/traces/*.json)
set(_abs "")
foreach(_f IN LISTS _files)
  list(APPEND _abs ${CMAKE_CURRENT_SOURCE_DIR}/${_f})
endforeach()
set(_out ${CMAKE_CURRENT_BINARY_DIR}/EmbeddedScenes.cpp)
add_custom_command(
  OUTPUT ${_out}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_out} "-DSHADERS=${_abs}" -DBASE=${CMAKE_CURRENT_SOURCE_DIR}
          -DNAMESPACE=pcvr::scenes -DHEADER=scenes/Embedded.h -P ${CMAKE_SOURCE_DIR}/shaders/embed.cmake
  DEPENDS ${_abs} ${CMAKE_SOURCE_DIR}/shaders/embed.cmake
  COMMENT "Embedding scenes and traces"
  VERBATIM)
add_library(pcvr_scenes STATIC ${_out})
target_include_directories(pcvr_scenes PUBLIC ${CMAKE_SOURCE_DIR})
