find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "Google Benchmark not found: benchmarks are not built")
  return()
endif()
# Each bench/bench_*.cpp is one Google Benchmark binary; none is part of the pass/fail suite.
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(_b IN LISTS _benches)
  get_filename_component(_name ${_b} NAME_WE)
  add_executable(${_name} ${_b})
  target_link_libraries(${_name} PRIVATE pcvr::core pcvr::cloud_io pcvr::cloud_scan pcvr::cloud_store pcvr::render
                        pcvr::app_session pcvr_scenes benchmark::benchmark)
  target_compile_definitions(${_name} PRIVATE PCVR_SHARED_DATA="${CMAKE_SOURCE_DIR}/../shared/data")
endforeach()
