cmake_minimum_required(VERSION 3.25)
project(pcvr VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PCVR_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PCVR_BUILD_TESTS "Build the GoogleTest suite" ON)
option(PCVR_BUILD_BENCH "Build the benchmarks" ON)

add_compile_options(-Wall -Wextra -Wpedantic -Wno-missing-field-initializers)
if(PCVR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# libFuzzer harnesses (tests/fuzz, tools/fuzz.sh): every library instrumented for coverage and
# built under ASan and UBSan; needs clang (CMAKE_CXX_COMPILER=clang++).
option(PCVR_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang)" OFF)
if(PCVR_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "PCVR_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(glm REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
# OpenImageIO through pkg-config: Debian's CMake config needs the command-line tools installed.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
pkg_check_modules(EGL REQUIRED IMPORTED_TARGET egl)
pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
# Overlay labels: glyphs rasterised as signed distance fields (libfreetype-dev).
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)
# OpenXR is required unless turned off on purpose: a missing package must not compile the
# headset backend (and its tests) out without a word.
option(PCVR_WITH_OPENXR "Build the OpenXR headset backend (needs libopenxr-dev)" ON)
if(PCVR_WITH_OPENXR)
  pkg_check_modules(OPENXR REQUIRED IMPORTED_TARGET openxr)
else()
  message(STATUS "pcvr: OpenXR backend off (PCVR_WITH_OPENXR=OFF): --hmd openxr exits with 3")
endif()

# pcvr_library(DIR DEPS...): one folder, one library pcvr_<DIR with / as _> (alias pcvr::...);
# public headers at the folder root, internals in detail/. Sources are every .cpp of the folder
# (and detail/). Which library may include which is checked by tools/check_layers.cmake.
function(pcvr_library dir)
  string(REPLACE "/" "_" name ${dir})
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/detail/*.cpp)
  add_library(pcvr_${name} STATIC ${_src})
  target_include_directories(pcvr_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(pcvr_${name} PUBLIC ${ARGN})
  add_library(pcvr::${name} ALIAS pcvr_${name})
endfunction()

add_subdirectory(shaders)
add_subdirectory(scenes)
pcvr_library(core glm::glm nlohmann_json::nlohmann_json Threads::Threads ${CMAKE_DL_LIBS})
# Coordinate reference systems through PROJ (libproj-dev): names, units, local metric frames.
# libproj is opened on first use (geo/detail/Proj.cpp), not linked: its 35 libraries would cost
# every process about 16 ms and 9 MB at start.
find_package(PROJ 9 REQUIRED CONFIG)
pcvr_library(geo pcvr::core ${CMAKE_DL_LIBS})
target_include_directories(pcvr_geo PRIVATE
  $<TARGET_PROPERTY:PROJ::proj,INTERFACE_INCLUDE_DIRECTORIES>)
target_compile_definitions(pcvr_geo PRIVATE
  PCVR_PROJ_SONAME="$<TARGET_SONAME_FILE_NAME:PROJ::proj>"
  PCVR_PROJ_PATH="$<TARGET_FILE:PROJ::proj>")
pcvr_library(cloud/io pcvr::core pcvr::geo)
# E57's XML section is read through pugixml (libpugixml-dev).
find_package(pugixml REQUIRED)
target_link_libraries(pcvr_cloud_io PRIVATE pugixml::pugixml)
pcvr_library(cloud/scan pcvr::cloud_io)
pcvr_library(cloud/store pcvr::cloud_io)
# Mesh models beside the points (docs/meshes.md): glTF 2.0 through tinygltf, OBJ through
# tinyobjloader's double build, textures through stb_image, levels of detail through meshoptimizer.
find_package(TinyGLTF REQUIRED CONFIG)
find_package(tinyobjloader REQUIRED CONFIG)
find_package(meshoptimizer REQUIRED CONFIG)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
pcvr_library(mesh pcvr::core)
target_link_libraries(pcvr_mesh PRIVATE TinyGLTF::TinyGLTF tinyobjloader::tinyobjloader_double
                      meshoptimizer::meshoptimizer PkgConfig::STB)
# LOD sources opened where they lie: stores, COPC files, EPT datasets (docs/sources.md).
pcvr_library(cloud/source pcvr::cloud_io pcvr::cloud_store)
# URLs through libcurl (libcurl4-openssl-dev): range requests, retries, a disk cache of ranges.
# libcurl is opened when the first URL is (cloud/source/detail/HttpBytes.cpp), not linked: its 27
# libraries (TLS, Kerberos, LDAP...) would add 6 MiB to every process's resident set at start,
# which pcvr build's memory bound counts.
find_package(CURL REQUIRED)
target_include_directories(pcvr_cloud_source PRIVATE ${CURL_INCLUDE_DIRS})
target_link_libraries(pcvr_cloud_source PRIVATE ${CMAKE_DL_LIBS})
target_compile_definitions(pcvr_cloud_source PRIVATE PCVR_CURL_SONAME="libcurl.so.4"
                           PCVR_CURL_PATH="${CURL_LIBRARIES}")
# RAII GL objects, below both hmd/ and render/; programs built from shaders embedded in pcvr_shaders.
pcvr_library(render/gl pcvr::core pcvr_shaders PkgConfig::EPOXY)
# The simulated headset needs none of these; DesktopHmd and OpenXrHmd draw into a GLFW window.
pcvr_library(hmd pcvr::core pcvr::render_gl PkgConfig::GLFW PkgConfig::EPOXY)
if(OPENXR_FOUND)
  pkg_check_modules(X11 REQUIRED IMPORTED_TARGET x11)  # the Xlib/GLX session binding
  target_link_libraries(pcvr_hmd PUBLIC PkgConfig::OPENXR PkgConfig::X11)
  target_compile_definitions(pcvr_hmd PUBLIC PCVR_HAVE_OPENXR=1)
endif()
pcvr_library(render pcvr::core pcvr::render_gl pcvr::cloud_store pcvr::mesh pcvr_shaders PkgConfig::EPOXY
             PkgConfig::EGL PkgConfig::GLFW PkgConfig::FREETYPE ${CMAKE_DL_LIBS})
# pcvr_module(NAME SOURCE USER PREFIX DEPS...): a module pcvr_NAME beside the program that USER
# loads on first use (core/Module.h), found through PREFIX_MODULE_NAME and PREFIX_MODULE_PATH.
function(pcvr_module name source user prefix)
  add_library(pcvr_${name} MODULE ${source})
  target_include_directories(pcvr_${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_libraries(pcvr_${name} PRIVATE ${ARGN})
  set_target_properties(pcvr_${name} PROPERTIES CXX_VISIBILITY_PRESET hidden
                                                LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
  add_dependencies(${user} pcvr_${name})
  target_compile_definitions(${user} PRIVATE
    ${prefix}_MODULE_NAME="$<TARGET_FILE_NAME:pcvr_${name}>"
    ${prefix}_MODULE_PATH="$<TARGET_FILE:pcvr_${name}>")
endfunction()
# OpenImageIO as a module that render/Image.cpp loads on the first image read or written: its
# 260 libraries would cost every process about 0.6 s of CPU at start (render/oiio/ImageOiio.cpp).
pcvr_module(image_oiio render/oiio/ImageOiio.cpp pcvr_render PCVR_IMAGE PkgConfig::OIIO)
pcvr_library(locomotion pcvr::core pcvr::hmd)
# The tools (measure, tape, gesture transform): pure logic; picks through interaction/Picker.h.
pcvr_library(interaction pcvr::core pcvr::hmd)
# The session: scene files, the frame step and replays; what app/ hands a command's work to.
pcvr_library(app/session pcvr::core pcvr::geo pcvr::cloud_io pcvr::cloud_scan pcvr::cloud_store pcvr::cloud_source pcvr::hmd pcvr::render
             pcvr::locomotion pcvr::interaction pcvr_scenes)
# The profile report states the version it was made by.
target_compile_definitions(pcvr_app_session PRIVATE PCVR_VERSION="${PROJECT_VERSION}")

# Thin clients (docs/serve.md): panoramas drawn through the session's renderer, the HTTP server.
pcvr_library(serve pcvr::app_session)
# HTTP through cpp-httplib (libcpp-httplib-dev) in a module that serve/Http.cpp loads for the
# first server: its OpenSSL, zlib and Brotli would cost every process about 4 MB at start.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pcvr_module(http serve/http/HttpModule.cpp pcvr_serve PCVR_HTTP PkgConfig::HTTPLIB)
# The browser client's files, embedded.
file(GLOB _web CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/serve/web/*.html
     ${CMAKE_CURRENT_SOURCE_DIR}/serve/web/*.js)
set(_web_out ${CMAKE_CURRENT_BINARY_DIR}/EmbeddedWeb.cpp)
add_custom_command(
  OUTPUT ${_web_out}
  COMMAND ${CMAKE_COMMAND} -DOUT=${_web_out} "-DSHADERS=${_web}" -DNAMESPACE=pcvr::serve::web
          -DHEADER=serve/web/Embedded.h -P ${CMAKE_CURRENT_SOURCE_DIR}/shaders/embed.cmake
  DEPENDS ${_web} ${CMAKE_CURRENT_SOURCE_DIR}/shaders/embed.cmake
  COMMENT "Embedding the web client"
  VERBATIM)
target_sources(pcvr_serve PRIVATE ${_web_out})

# The pcvr command line: app/*.cpp only parses and wires libraries together.
file(GLOB _app_src CONFIGURE_DEPENDS app/*.cpp)
add_executable(pcvr ${_app_src})
target_link_libraries(pcvr PRIVATE pcvr_scenes pcvr::app_session pcvr::cloud_scan pcvr::cloud_source
                      pcvr::serve)
target_include_directories(pcvr PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

if(PCVR_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PCVR_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(PCVR_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
