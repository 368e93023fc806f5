# Embeds every shader of this folder into the binary: a generated .cpp holds each file as a string,
# looked up by file name through render's ShaderSource (shaders/Embedded.h).
file(GLOB _shaders CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.vert ${CMAKE_CURRENT_SOURCE_DIR}/*.frag
     ${CMAKE_CURRENT_SOURCE_DIR}/*.comp ${CMAKE_CURRENT_SOURCE_DIR}/*.glsl)
set(_out ${CMAKE_CURRENT_BINARY_DIR}/EmbeddedShaders.cpp)
add_custom_command(
  OUTPUT ${_out}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_out} "-DSHADERS=${_shaders}" -DNAMESPACE=pcvr::shaders
          -DHEADER=shaders/Embedded.h -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${_shaders} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "Embedding shaders"
  VERBATIM)
add_library(pcvr_shaders STATIC ${_out})
target_include_directories(pcvr_shaders PUBLIC ${CMAKE_SOURCE_DIR})
