include(GoogleTest)

# The Python test packages (tools/setup installs them into build/venv; other build folders, such as
# the sanitizer build, share that one).
set(SCATREE_VENV "${CMAKE_BINARY_DIR}/venv" CACHE PATH "venv with the Python test packages")

add_library(scatree_test_support STATIC support/support.cpp)
target_include_directories(scatree_test_support PUBLIC ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(scatree_test_support PUBLIC GTest::gtest scatree_core nlohmann_json::nlohmann_json)
target_compile_definitions(scatree_test_support PUBLIC
  SCATREE_BINARY="$<TARGET_FILE:scatree>"
  SCATREE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# One test executable per folder, each a ctest target of its own.
function(scatree_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE scatree_test_support GTest::gtest_main)
  add_dependencies(${name} scatree)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${name})
endfunction()

scatree_test(test_core core/test_core.cpp)
target_link_libraries(test_core PRIVATE scatree_core)

scatree_test(test_io io/test_mesh.cpp)
target_link_libraries(test_io PRIVATE scatree_io)

scatree_test(test_graph graph/test_parse.cpp graph/test_evaluate.cpp graph/test_registry.cpp graph/test_cache_keys.cpp $<TARGET_OBJECTS:scatree_nodes>)
target_link_libraries(test_graph PRIVATE scatree_nodes scatree_graph)

scatree_test(test_cli cli/test_cli.cpp cli/test_outputs.cpp cli/test_exports.cpp cli/test_attraction.cpp cli/test_growth_graph.cpp cli/test_hardening.cpp)
target_link_libraries(test_cli PRIVATE OpenVDB::openvdb scatree_io)

scatree_test(test_volume volume/test_volume.cpp volume/test_scatter.cpp volume/test_level_set_io.cpp volume/test_winding.cpp volume/test_triangle_band.cpp)
target_link_libraries(test_volume PRIVATE scatree_volume scatree_sampling scatree_meshing OpenVDB::openvdb TBB::tbb)

# Benchmarks: built with the tests, run by tools/bench (never by ctest).
find_package(benchmark REQUIRED)
add_executable(bench_volume bench/bench_volume.cpp)
target_link_libraries(bench_volume PRIVATE scatree_volume scatree_sampling scatree_meshing benchmark::benchmark)
set_target_properties(bench_volume PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

scatree_test(test_sca sca/test_growth.cpp sca/test_skeleton.cpp sca/test_grow_time.cpp)
target_link_libraries(test_sca PRIVATE scatree_sca scatree_skeleton scatree_volume scatree_io TBB::tbb)
add_executable(bench_growth bench/bench_growth.cpp)
target_link_libraries(bench_growth PRIVATE scatree_sca benchmark::benchmark)
target_include_directories(bench_growth PRIVATE ${PROJECT_SOURCE_DIR}/tests)
set_target_properties(bench_growth PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

scatree_test(test_tubes tubes/test_tubes.cpp tubes/test_tree_quality.cpp tubes/test_voxel_bound.cpp)
target_link_libraries(test_tubes PRIVATE scatree_tubes scatree_sca scatree_volume scatree_skeleton scatree_io scatree_meshing)

# Output files checked with Python libraries (installed into build/venv by tools/setup).
add_test(NAME Usda.OpensInUsdAndMatchesTheObj
         COMMAND ${SCATREE_VENV}/bin/python ${PROJECT_SOURCE_DIR}/tests/python/check_usda.py
                 $<TARGET_FILE:scatree> ${CMAKE_CURRENT_BINARY_DIR}/usda_check)
add_test(NAME Usd.StageWithInstancedLeavesMatchesTheObjsThePointsAndTheReport
         COMMAND ${SCATREE_VENV}/bin/python ${PROJECT_SOURCE_DIR}/tests/python/check_usd_stage.py
                 $<TARGET_FILE:scatree> ${CMAKE_CURRENT_BINARY_DIR}/usd_stage_check)
add_test(NAME Usd.TimeSamplesHoldEveryFrameWithTopologyOnlyWhereItChanges
         COMMAND ${SCATREE_VENV}/bin/python ${PROJECT_SOURCE_DIR}/tests/python/check_usd_animation.py
                 $<TARGET_FILE:scatree> ${CMAKE_CURRENT_BINARY_DIR}/usd_animation_check)
add_executable(bench_tubes bench/bench_tubes.cpp)
target_link_libraries(bench_tubes PRIVATE scatree_tubes scatree_sca scatree_meshing scatree_volume OpenVDB::openvdb benchmark::benchmark)
target_include_directories(bench_tubes PRIVATE ${PROJECT_SOURCE_DIR}/tests)
set_target_properties(bench_tubes PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

scatree_test(test_render render/test_render.cpp render/test_final_frames.cpp render/test_barks.cpp)
target_link_libraries(test_render PRIVATE scatree_render OpenEXR::OpenEXR)

add_executable(bench_render bench/bench_render.cpp)
target_link_libraries(bench_render PRIVATE scatree_render scatree_sca benchmark::benchmark)
target_include_directories(bench_render PRIVATE ${PROJECT_SOURCE_DIR}/tests)
set_target_properties(bench_render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# The farm template, checked and run with Open Job Description's tools (openjd-cli, in build/venv).
add_test(NAME Farm.TemplateChecksAndRunsThreeFramesFromTheCache
         COMMAND ${SCATREE_VENV}/bin/python ${PROJECT_SOURCE_DIR}/tests/farm/check_farm.py
                 $<TARGET_FILE:scatree> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/farm_check)

add_test(NAME Farm.RandomBatchInChunksIsTheLocalBatch
         COMMAND ${SCATREE_VENV}/bin/python ${PROJECT_SOURCE_DIR}/tests/farm/check_random_farm.py
                 $<TARGET_FILE:scatree> ${CMAKE_CURRENT_BINARY_DIR}/random_farm_check)

# Every scene in scenes/ is a smoke test, run small (DETAIL 0.25, one frame) and checked for what it shows.
foreach(scene default topiary spruce heart teapot krummholz weeping windswept cage squiggly selfgen forest roots coral grow wind
              willow_layering)
  add_test(NAME Scene.${scene}
           COMMAND ${SCATREE_VENV}/bin/python ${PROJECT_SOURCE_DIR}/tests/scenes/check_scene.py
                   $<TARGET_FILE:scatree> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/scene_check ${scene})
endforeach()

add_test(NAME Random.BatchesReproduceAndRedrawStalledTrees
         COMMAND ${SCATREE_VENV}/bin/python ${PROJECT_SOURCE_DIR}/tests/python/check_random.py
                 $<TARGET_FILE:scatree> ${CMAKE_CURRENT_BINARY_DIR}/random_check)

# The mesh and point readers on hostile input (what tests/fuzz found).
scatree_test(test_io_readers io/test_readers.cpp)
target_link_libraries(test_io_readers PRIVATE scatree_io)

# Skeleton files read back (file_skeleton): round trips, forests from edges, refusals.
scatree_test(test_io_skeleton io/test_skeleton_read.cpp)
target_link_libraries(test_io_skeleton PRIVATE scatree_io)

# Decimation (meshoptimizer) against CGAL's edge collapse: the test, and the benchmark on the default tree.
scatree_test(test_decimate meshing/test_decimate.cpp)
target_link_libraries(test_decimate PRIVATE scatree_meshing scatree_tubes scatree_sca scatree_skeleton scatree_volume CGAL::CGAL)
# check_mesh on a file, for the scale benchmark.
add_executable(bench_mesh_check bench/mesh_check.cpp)
target_link_libraries(bench_mesh_check PRIVATE scatree_meshing scatree_io)

# Meshing tile by tile against meshing the whole grid.
scatree_test(test_tiled_mesh meshing/test_tiled_mesh.cpp)
target_link_libraries(test_tiled_mesh PRIVATE scatree_meshing scatree_tubes scatree_sca scatree_skeleton scatree_volume TBB::tbb)
add_executable(bench_decimate bench/bench_decimate.cpp)
target_link_libraries(bench_decimate PRIVATE scatree_meshing scatree_io CGAL::CGAL benchmark::benchmark)
target_compile_definitions(bench_decimate PRIVATE SCATREE_BINARY="$<TARGET_FILE:scatree>" SCATREE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  SCATREE_BENCH_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(bench_decimate scatree)
set_target_properties(bench_decimate PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# Trees that move: skeleton_wind and mesh_deform, in the library and through the binary; and their benchmark.
scatree_test(test_motion sca/test_motion.cpp)
target_link_libraries(test_motion PRIVATE scatree_skeleton scatree_meshing scatree_sca scatree_io TBB::tbb)
add_executable(bench_motion bench/bench_motion.cpp)
target_link_libraries(bench_motion PRIVATE scatree_skeleton scatree_meshing scatree_sca benchmark::benchmark)
target_include_directories(bench_motion PRIVATE ${PROJECT_SOURCE_DIR}/tests)
set_target_properties(bench_motion PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# `scatree serve`: the security refusals and the JSON API over HTTP, then the page in headless Chromium (Selenium).
add_test(NAME Studio.RefusesForeignRequestsAndServesTheGraphApi
         COMMAND ${SCATREE_VENV}/bin/python ${PROJECT_SOURCE_DIR}/tests/studio/check_api.py
                 $<TARGET_FILE:scatree> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/studio_api_check)
add_test(NAME Studio.PageShowsTheTreeAndRegrowsItOnASliderEdit
         COMMAND ${SCATREE_VENV}/bin/python ${PROJECT_SOURCE_DIR}/tests/studio/check_browser.py
                 $<TARGET_FILE:scatree> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/studio_browser_check)
add_test(NAME Studio.ViewportLayersGizmosRendersAndGallery
         COMMAND ${SCATREE_VENV}/bin/python ${PROJECT_SOURCE_DIR}/tests/studio/check_tools.py
                 $<TARGET_FILE:scatree> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/studio_tools_check)
set_tests_properties(Studio.RefusesForeignRequestsAndServesTheGraphApi Studio.PageShowsTheTreeAndRegrowsItOnASliderEdit
                     Studio.ViewportLayersGizmosRendersAndGallery PROPERTIES TIMEOUT 600)
