include(GoogleTest)

# One test program; each file covers one area of the pipeline.
set(RT_TEST_SOURCES
  unit/test_sphere.cpp
  unit/test_triangle.cpp
  unit/test_cylinder.cpp
  unit/test_camera.cpp
  unit/test_optics.cpp
  unit/test_scene_loader.cpp
  unit/test_image_io.cpp
  unit/test_image_compare.cpp
  unit/test_texture.cpp
  unit/test_obj_loader.cpp
  unit/test_mtl.cpp
  unit/test_polygon.cpp
  unit/test_mesh_transform.cpp
  unit/test_render.cpp
  unit/test_bvh.cpp
  unit/test_mesh_scene.cpp
  unit/test_pathtracing.cpp
  unit/test_sampler.cpp
  unit/test_adaptive.cpp
  unit/test_light_sampling.cpp
  unit/test_bsdf_sampling.cpp
)

add_executable(raytracer_tests ${RT_TEST_SOURCES})
target_link_libraries(raytracer_tests PRIVATE raytracer_lib nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main)
target_compile_definitions(raytracer_tests PRIVATE
  RT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
  RT_BINARY_PATH="$<TARGET_FILE:raytracer>"
  RT_IMGDIFF_PATH="$<TARGET_FILE:imgdiff>")
add_dependencies(raytracer_tests raytracer imgdiff)
gtest_discover_tests(raytracer_tests DISCOVERY_TIMEOUT 60)

# Thousands of broken variants of valid scenes: a clean error or a render,
# never a crash or a partial file.
add_test(NAME Robustness.MutatedScenes
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/robustness/mutate_scenes.py $<TARGET_FILE:raytracer>
                 ${CMAKE_SOURCE_DIR}/jsons/area_light.json ${CMAKE_CURRENT_SOURCE_DIR}/robustness/mesh_scene.json)
# The same for a path-traced scene lit only by emissive spheres: the light
# BVH and the shape samplers meet every broken value.
add_test(NAME Robustness.MutatedPathTracedScene
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/robustness/mutate_scenes.py $<TARGET_FILE:raytracer>
                 ${CMAKE_CURRENT_SOURCE_DIR}/references/pathtracing/emissive_spheres.json)

# TestSuite scenes against the independent float64 Python renderer.
add_test(NAME IndependentReference.TestSuite
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_testsuite.sh
                 $<TARGET_FILE:raytracer> $<TARGET_FILE:imgdiff>)

if(RAYTRACER_BUILD_BENCH)
  add_subdirectory(bench)
endif()
