include(GoogleTest)

# One test program; each file covers one area of the pipeline.
set(RT_TEST_SOURCES
  unit/test_intersection.cpp
  unit/test_camera.cpp
  unit/test_optics.cpp
  unit/test_scene_loader.cpp
  unit/test_image_io.cpp
  unit/test_image_compare.cpp
  unit/test_texture.cpp
  unit/test_obj_loader.cpp
  unit/test_render.cpp
  unit/test_mesh_scene.cpp
)

add_executable(raytracer_tests ${RT_TEST_SOURCES})
target_link_libraries(raytracer_tests PRIVATE raytracer_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(raytracer_tests PRIVATE
  RT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  RT_BINARY_PATH="$<TARGET_FILE:raytracer>"
  RT_IMGDIFF_PATH="$<TARGET_FILE:imgdiff>")
add_dependencies(raytracer_tests raytracer imgdiff)
gtest_discover_tests(raytracer_tests DISCOVERY_TIMEOUT 60)

# TestSuite scenes against the independent float64 Python renderer.
add_test(NAME IndependentReference.TestSuite
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_testsuite.sh
                 $<TARGET_FILE:raytracer> $<TARGET_FILE:imgdiff>)

if(RAYTRACER_BUILD_BENCH)
  add_subdirectory(bench)
endif()
