find_package(GTest REQUIRED)
include(GoogleTest)

# Helpers every test binary may use: paths to ../shared/data and a scratch folder.
add_library(pcvr_test_support STATIC support/TestData.cpp support/XServer.cpp support/MeshFiles.cpp
            support/HttpServer.cpp)
target_include_directories(pcvr_test_support PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(pcvr_test_support PRIVATE
  PCVR_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data"
  PCVR_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  PCVR_TEST_SCRATCH="${CMAKE_BINARY_DIR}/test-scratch")
target_link_libraries(pcvr_test_support PUBLIC pcvr::core GTest::gtest PRIVATE PkgConfig::STB)

# pcvr_test(MODULE DEPS...): tests/MODULE/test_*.cpp become the binary test_MODULE.
function(pcvr_test module)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/test_*.cpp)
  if(NOT _src)
    return()
  endif()
  add_executable(test_${module} ${_src})
  target_link_libraries(test_${module} PRIVATE ${ARGN} pcvr_test_support GTest::gtest GTest::gmock
                                               GTest::gtest_main)
  gtest_discover_tests(test_${module} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${module})
endfunction()

# A strict OpenXR runtime standing in for Monado's simulated headset (tests/hmd/xr_runtime): the
# Khronos loader loads it through the manifest below when XR_RUNTIME_JSON names it.
if(OPENXR_FOUND)
  add_library(pcvr_test_xr_runtime MODULE hmd/xr_runtime/TestRuntime.cpp)
  target_include_directories(pcvr_test_xr_runtime PRIVATE ${OPENXR_INCLUDE_DIRS})
  target_link_libraries(pcvr_test_xr_runtime PRIVATE PkgConfig::EPOXY glm::glm
                                                     nlohmann_json::nlohmann_json)
  set_target_properties(pcvr_test_xr_runtime PROPERTIES CXX_VISIBILITY_PRESET hidden)
  set(PCVR_TEST_XR_MANIFEST ${CMAKE_BINARY_DIR}/tests/pcvr_test_xr_runtime.json)
  file(GENERATE OUTPUT ${PCVR_TEST_XR_MANIFEST} CONTENT "{
  \"file_format_version\": \"1.0.0\",
  \"runtime\": {
    \"name\": \"pcvr test runtime\",
    \"library_path\": \"$<TARGET_FILE:pcvr_test_xr_runtime>\"
  }
}
")
endif()

# pcvr_uses_test_runtime(TARGET): the test binary finds the manifest at PCVR_TEST_XR_RUNTIME_JSON.
function(pcvr_uses_test_runtime target)
  if(TARGET pcvr_test_xr_runtime)
    add_dependencies(${target} pcvr_test_xr_runtime)
    target_compile_definitions(${target} PRIVATE
                               PCVR_TEST_XR_RUNTIME_JSON="${PCVR_TEST_XR_MANIFEST}")
  endif()
endfunction()

pcvr_test(core pcvr::core)
pcvr_test(geo pcvr::geo)
pcvr_test(cloud pcvr::cloud_io pcvr::cloud_scan pcvr::cloud_store)
pcvr_test(hmd pcvr::hmd pcvr::render)
pcvr_uses_test_runtime(test_hmd)
pcvr_test(mesh pcvr::mesh)
pcvr_test(render pcvr::render pcvr::mesh pcvr::cloud_io pcvr::cloud_store pcvr::cloud_scan)
pcvr_test(locomotion pcvr::locomotion)
pcvr_test(interaction pcvr::interaction)
pcvr_test(source pcvr::cloud_source pcvr::render pcvr::cloud_io pcvr::cloud_store)
pcvr_test(session pcvr::app_session pcvr::cloud_scan)
pcvr_test(serve pcvr::serve pcvr::cloud_io PkgConfig::HTTPLIB)

# End-to-end tests run the built pcvr binary (tests never link app/).
file(GLOB _app_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/test_*.cpp)
if(_app_tests)
  add_executable(test_app ${_app_tests} app/RunPcvr.cpp support/TlsServer.cpp)
  target_link_libraries(test_app PRIVATE pcvr::hmd pcvr::render pcvr_test_support GTest::gtest
                                         GTest::gtest_main nlohmann_json::nlohmann_json
                                         PkgConfig::HTTPLIB)
  target_compile_definitions(test_app PRIVATE PCVR_BINARY="$<TARGET_FILE:pcvr>")
  add_dependencies(test_app pcvr)
  pcvr_uses_test_runtime(test_app)
  gtest_discover_tests(test_app DISCOVERY_TIMEOUT 60 PROPERTIES LABELS app)
endif()

# Layering: each library includes only those below it (tools/check_layers.cmake); the second test
# checks that the check itself fails on a tree with one breach.
add_test(NAME Layers.SourceTreeKeepsToItsLayers
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -P ${CMAKE_SOURCE_DIR}/tools/check_layers.cmake)
add_test(NAME Layers.ABreachFailsTheCheck
         COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/support/layers_breach
                 -P ${CMAKE_SOURCE_DIR}/tools/check_layers.cmake)
set_tests_properties(Layers.SourceTreeKeepsToItsLayers Layers.ABreachFailsTheCheck PROPERTIES LABELS layers)
set_tests_properties(Layers.ABreachFailsTheCheck PROPERTIES PASS_REGULAR_EXPRESSION "check_layers: 1 includes break the layering")

# A skipped test fails the suite (tools/test.sh runs tools/check_skips.sh on ctest's log): the check
# fails on a log with one skip and passes it only where the skip is allowed.
add_test(NAME Tools.ASkipFailsTheSuite
         COMMAND ${CMAKE_SOURCE_DIR}/tools/check_skips.sh ${CMAKE_CURRENT_SOURCE_DIR}/support/skips/ctest_with_a_skip.log)
add_test(NAME Tools.AnAllowedSkipPasses
         COMMAND ${CMAKE_COMMAND} -E env ALLOWED=^OpenXrRuntime\\.
                 ${CMAKE_SOURCE_DIR}/tools/check_skips.sh ${CMAKE_CURRENT_SOURCE_DIR}/support/skips/ctest_with_a_skip.log)
set_tests_properties(Tools.ASkipFailsTheSuite Tools.AnAllowedSkipPasses PROPERTIES LABELS tools)
set_tests_properties(Tools.ASkipFailsTheSuite PROPERTIES
                     PASS_REGULAR_EXPRESSION "check_skips: 1 tests did not run.*OpenXrRuntime.Session \\(Skipped\\)")
set_tests_properties(Tools.AnAllowedSkipPasses PROPERTIES PASS_REGULAR_EXPRESSION "check_skips: every test ran")
