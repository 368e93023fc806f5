# Checks that each library includes only the libraries below it (docs/architecture.md, "Layers").
# cmake -DSOURCE_DIR=<tree> -P tools/check_layers.cmake; exits non-zero listing each breach.
#
# A file belongs to the longest library folder its path starts with; an include "X/Y.h" names the
# longest library folder X/Y.h starts with. Includes outside the table (system, generated
# shaders/ and scenes/ headers) are not checked here.

cmake_minimum_required(VERSION 3.25)

if(NOT SOURCE_DIR)
  message(FATAL_ERROR "check_layers: pass -DSOURCE_DIR=<source tree>")
endif()

# library;libraries it may include besides itself (";"-lists inside one string, "," between).
set(_layers
  "core:"
  "geo:core"
  "cloud/io:core,geo"
  "cloud/scan:core,cloud/io"
  "cloud/store:core,geo,cloud/io"
  "mesh:core"
  "cloud/source:core,geo,cloud/io,cloud/store"
  "render/gl:core,shaders"
  "hmd:core,render/gl"
  "render:core,render/gl,cloud/io,cloud/store,mesh,shaders"
  "locomotion:core,hmd"
  "interaction:core,hmd"
  "app/session:core,geo,render/gl,cloud/io,cloud/scan,cloud/store,cloud/source,mesh,hmd,render,locomotion,interaction,scenes"
  "serve:core,geo,render/gl,cloud/io,cloud/store,mesh,render,interaction,app/session,scenes"
  "app:core,geo,render/gl,cloud/io,cloud/scan,cloud/store,cloud/source,mesh,hmd,render,locomotion,interaction,app/session,serve,scenes")

set(_libs "")
foreach(_entry IN LISTS _layers)
  string(REPLACE ":" ";" _parts "${_entry}")
  list(GET _parts 0 _lib)
  list(LENGTH _parts _n)
  set(_allowed "${_lib}")
  if(_n GREATER 1)
    list(GET _parts 1 _below)
    string(REPLACE "," ";" _below "${_below}")
    list(APPEND _allowed ${_below})
  endif()
  set(_allowed_${_lib} "${_allowed}")
  list(APPEND _libs "${_lib}")
endforeach()

# The longest library folder that path starts with, or "" (sets OUT).
function(_owner path out)
  set(_best "")
  foreach(_lib IN LISTS _libs)
    string(LENGTH "${_lib}/" _len)
    string(SUBSTRING "${path}" 0 ${_len} _head)
    string(LENGTH "${_best}" _bestLen)
    if(_head STREQUAL "${_lib}/" AND _len GREATER _bestLen)
      set(_best "${_lib}")
    endif()
  endforeach()
  set(${out} "${_best}" PARENT_SCOPE)
endfunction()

set(_breaches 0)
set(_checked 0)
foreach(_lib IN LISTS _libs)
  file(GLOB_RECURSE _files RELATIVE "${SOURCE_DIR}" "${SOURCE_DIR}/${_lib}/*.h"
       "${SOURCE_DIR}/${_lib}/*.cpp")
  foreach(_file IN LISTS _files)
    _owner("${_file}" _from)
    if(NOT _from STREQUAL _lib)
      continue()  # a file of a nested library, checked under that library
    endif()
    math(EXPR _checked "${_checked} + 1")
    file(STRINGS "${SOURCE_DIR}/${_file}" _includes REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
    foreach(_line IN LISTS _includes)
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*\"([^\"]*)\".*" "\\1" _inc "${_line}")
      if(_inc MATCHES "^(shaders|scenes)/")
        string(REGEX REPLACE "/.*" "" _to "${_inc}")
      else()
        _owner("${_inc}" _to)
      endif()
      if(_to STREQUAL "")
        continue()
      endif()
      if(NOT _to IN_LIST _allowed_${_lib})
        message(SEND_ERROR "${_file}: includes \"${_inc}\": ${_lib} may include only ${_allowed_${_lib}}")
        math(EXPR _breaches "${_breaches} + 1")
      endif()
    endforeach()
  endforeach()
endforeach()

if(_checked EQUAL 0)
  message(FATAL_ERROR "check_layers: no source file found under ${SOURCE_DIR}")
endif()
if(_breaches GREATER 0)
  message(FATAL_ERROR "check_layers: ${_breaches} includes break the layering")
endif()
message(STATUS "check_layers: ${_checked} files keep to their layers")
