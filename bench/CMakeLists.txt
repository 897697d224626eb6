# Google Benchmark programs: stage combinations, fused vs unfused vs plain OpenCV.
find_package(benchmark REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS video)

# The benchmark programs (scripts/build builds them; scripts/test, which CI runs, does not:
# they are a third of a clean build's compile time, and no test runs them).
if(OTRACK_BUILD_BENCH)
  add_executable(bench_spheres bench_spheres.cpp)
  target_link_libraries(bench_spheres PRIVATE otrack::compiled otrack_warnings benchmark::benchmark opencv_video)
  # The baseline is written the way a user would write it, not to otrack's warning bar.
  target_compile_options(bench_spheres PRIVATE -Wno-old-style-cast -Wno-conversion -Wno-shadow)

  add_executable(bench_aruco bench_aruco.cpp)
  target_link_libraries(bench_aruco PRIVATE otrack::compiled otrack_warnings benchmark::benchmark)
  if(TARGET otrack::apriltag)
    target_link_libraries(bench_aruco PRIVATE otrack::apriltag)
    target_compile_definitions(bench_aruco PRIVATE OTRACK_BENCH_APRILTAG)
  endif()

  # The overlay's taps and a disabled overlay against the plain method; synthetic frame cost.
  find_package(nlohmann_json 3 REQUIRED)
  add_executable(bench_overlay bench_overlay.cpp)
  target_link_libraries(bench_overlay PRIVATE otrack::compiled otrack_warnings benchmark::benchmark nlohmann_json::nlohmann_json
                        opencv_highgui opencv_videoio)

  # The soak: 100,000 frames through otrack-track's pipeline; RSS and heap allocations per frame.
  add_executable(bench_soak bench_soak.cpp)
  target_link_libraries(bench_soak PRIVATE otrack::compiled otrack_warnings benchmark::benchmark)

  # OpenIGTLink streaming: the frame loop with the sink against without; 1 kHz for 10 s.
  if(TARGET otrack::igtl)
    add_executable(bench_igtl bench_igtl.cpp)
    target_link_libraries(bench_igtl PRIVATE otrack::compiled otrack::igtl otrack_warnings benchmark::benchmark)
  endif()

  # A four-camera rig: one thread against two, and per camera against the mono method.
  add_executable(bench_rig bench_rig.cpp)
  target_link_libraries(bench_rig PRIVATE otrack::compiled otrack_warnings benchmark::benchmark)

  # Box tracking with experts: a detector alone, with KLT, with KLT and flow; the learned detector.
  add_executable(bench_box bench_box.cpp)
  target_link_libraries(bench_box PRIVATE otrack::compiled otrack_warnings benchmark::benchmark)

  # A tool without markers: the edge tracker alone and with KLT on the rendered instrument.
  add_executable(bench_edges bench_edges.cpp)
  target_link_libraries(bench_edges PRIVATE otrack::compiled otrack_warnings benchmark::benchmark)

  # The runtime layer (pipelines by name, parameters by name) against the same pipeline used
  # directly.
  add_executable(bench_runtime bench_runtime.cpp)
  target_link_libraries(bench_runtime PRIVATE otrack::compiled otrack_warnings benchmark::benchmark)
endif()

# The worked example of otrack/bench/pipeline_benchmark.hpp: a user's own combinations.
add_executable(bench_my_pipeline bench_my_pipeline.cpp)
target_link_libraries(bench_my_pipeline PRIVATE otrack::compiled otrack_warnings benchmark::benchmark)

# The benchmark helper's worked example, briefly: every row reported, the baseline at 1, each
# stage named (otrack/bench/pipeline_benchmark.hpp).
if(OTRACK_BUILD_TESTS)
  add_test(NAME "bench_my_pipeline: rows, ratios to the baseline and per-stage times in one run"
           COMMAND bench_my_pipeline --benchmark_min_time=0.02)
  set_tests_properties("bench_my_pipeline: rows, ratios to the baseline and per-stage times in one run" PROPERTIES
    PASS_REGULAR_EXPRESSION "sphere_tracker +[0-9.]+ +1\\.000 +[0-9.]+ % +\\(baseline\\).*my counting stage +[0-9.]+ +[0-9.]+ .*per stage.*blobs\\+windows +[0-9.]+.*pose +[0-9.]+")
endif()
