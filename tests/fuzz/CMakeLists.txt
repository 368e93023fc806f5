# libFuzzer harnesses, one per reader and file format (tools/fuzz.sh builds and runs them; CI runs
# each for a short fixed time). Configured only with PCVR_FUZZ=ON, which needs clang: every
# library is then built with -fsanitize=fuzzer-no-link,address,undefined.

add_library(pcvr_fuzz_support INTERFACE)
target_include_directories(pcvr_fuzz_support INTERFACE ${CMAKE_SOURCE_DIR})

# The parsers of traces and scenes without the GL, window and headset code around them (a build
# of every library under clang and ASan would take CI longer than the fuzzing): the pure-logic
# sources they use, in one static library, so only what a harness calls is linked.
add_library(pcvr_fuzz_logic STATIC
  ${CMAKE_SOURCE_DIR}/hmd/Trace.cpp ${CMAKE_SOURCE_DIR}/hmd/Script.cpp
  ${CMAKE_SOURCE_DIR}/hmd/Profiles.cpp ${CMAKE_SOURCE_DIR}/hmd/Hmd.cpp
  ${CMAKE_SOURCE_DIR}/hmd/HiddenArea.cpp ${CMAKE_SOURCE_DIR}/hmd/Effects.cpp
  ${CMAKE_SOURCE_DIR}/locomotion/Config.cpp ${CMAKE_SOURCE_DIR}/locomotion/Locomotion.cpp
  ${CMAKE_SOURCE_DIR}/locomotion/SurfacePick.cpp
  ${CMAKE_SOURCE_DIR}/interaction/Config.cpp ${CMAKE_SOURCE_DIR}/interaction/Tools.cpp
  ${CMAKE_SOURCE_DIR}/interaction/Geometry.cpp ${CMAKE_SOURCE_DIR}/interaction/Measurement.cpp
  ${CMAKE_SOURCE_DIR}/interaction/Gesture.cpp
  ${CMAKE_SOURCE_DIR}/render/RenderSettings.cpp ${CMAKE_SOURCE_DIR}/render/PostEffects.cpp
  ${CMAKE_SOURCE_DIR}/render/Layers.cpp
  ${CMAKE_SOURCE_DIR}/app/session/Scene.cpp ${CMAKE_SOURCE_DIR}/app/session/Generated.cpp
  ${CMAKE_SOURCE_DIR}/app/session/CloudUnits.cpp ${CMAKE_SOURCE_DIR}/app/session/Look.cpp
  ${CMAKE_SOURCE_DIR}/render/QualityController.cpp)
target_include_directories(pcvr_fuzz_logic PUBLIC ${CMAKE_SOURCE_DIR})
# cloud_source: a scene's cloud may be a URL (cloud::isUrl).
target_link_libraries(pcvr_fuzz_logic PUBLIC pcvr::cloud_source pcvr::cloud_store pcvr::cloud_scan
                      pcvr::mesh pcvr::core)

set(PCVR_FUZZERS "")
# pcvr_fuzzer(NAME LIBS...): fuzz_NAME.cpp becomes the harness fuzz_NAME.
function(pcvr_fuzzer name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE pcvr_fuzz_support ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(PCVR_FUZZERS ${PCVR_FUZZERS} fuzz_${name} PARENT_SCOPE)
endfunction()

pcvr_fuzzer(las pcvr::cloud_io)
pcvr_fuzzer(laz pcvr::cloud_io)
pcvr_fuzzer(ply pcvr::cloud_io)
pcvr_fuzzer(text pcvr::cloud_io)
pcvr_fuzzer(e57 pcvr::cloud_io)
pcvr_fuzzer(store pcvr::cloud_store)
pcvr_fuzzer(copc pcvr::cloud_source)
pcvr_fuzzer(ept pcvr::cloud_source)
pcvr_fuzzer(trace pcvr_fuzz_logic)
pcvr_fuzzer(scene pcvr_fuzz_logic)
pcvr_fuzzer(mesh pcvr::mesh)

add_executable(make_fuzz_seeds make_fuzz_seeds.cpp)
target_link_libraries(make_fuzz_seeds PRIVATE pcvr::cloud_store)

add_custom_target(pcvr_fuzzers DEPENDS ${PCVR_FUZZERS} make_fuzz_seeds)
