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
  unit/test_exr.cpp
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
  unit/test_ray_offset.cpp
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
# What a new user ran into (issue 9): OUTPUT folders and devices, never the
# scene overwritten, every signal cleaned up, symlinks, stdin, messages.
add_test(NAME Robustness.NewUserCases
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/robustness/new_user.py $<TARGET_FILE:raytracer> ${CMAKE_SOURCE_DIR})

# Input that asks for more than the machine gives (issue 9): JSON nested a
# million deep, textures and films too large for the cap or the memory limit.
if(RAYTRACER_SANITIZE)
  set(RT_LIMITS_FLAGS --sanitized)
endif()
add_test(NAME Robustness.ResourceLimits
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/robustness/limits.py $<TARGET_FILE:raytracer> ${RT_LIMITS_FLAGS})

# The same for a path-traced scene lit only by emissive spheres: the light
# BVH and the shape samplers meet every broken value.
add_test(NAME Robustness.MutatedPathTracedScene
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/robustness/mutate_scenes.py $<TARGET_FILE:raytracer>
                 ${CMAKE_CURRENT_SOURCE_DIR}/references/pathtracing/emissive_spheres.json)

# Farm parts, merge and checkpoints (SIGKILL at 10/50/90%) give the bytes of
# the one-process render; every bad part or checkpoint is one clear error.
add_test(NAME Distributed.SplitRender
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/distributed/split_render.py $<TARGET_FILE:raytracer>
                 ${CMAKE_CURRENT_SOURCE_DIR}/references/pathtracing/cornell_diffuse.json)

# mpirun -np 2 and 3 (x 1 and 2 threads) give the one-process bytes; a killed
# rank ends the job without output. Loopback only; skipped without MPI.
add_library(loopback_only MODULE distributed/loopback_only.cpp)
target_link_libraries(loopback_only PRIVATE ${CMAKE_DL_LIBS})
# Never sanitized (it is preloaded into mpirun too, which is not), so it does
# not link rt_options; in sanitizer builds it keeps Open MPI's plugins loaded.
if(RAYTRACER_SANITIZE)
  target_compile_definitions(loopback_only PRIVATE RT_KEEP_PLUGINS_LOADED)
endif()
add_test(NAME Distributed.MpiRender
         COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/distributed/mpi_render.py $<TARGET_FILE:raytracer>
                 ${CMAKE_CURRENT_SOURCE_DIR}/references/pathtracing/cornell_diffuse.json
                 $<TARGET_FILE:loopback_only>)
set_tests_properties(Distributed.MpiRender PROPERTIES SKIP_RETURN_CODE 77)

# TestSuite scenes against the independent float64 Python renderer.
add_test(NAME IndependentReference.TestSuite
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reference/check_testsuite.sh
                 $<TARGET_FILE:raytracer> $<TARGET_FILE:imgdiff>)

add_subdirectory(fuzz)

# Sanitized binaries run 3-10x slower: the scripts that run thousands of
# renders would pass ctest's default 1500 s.
if(RAYTRACER_SANITIZE)
  set_tests_properties(Robustness.MutatedScenes Robustness.NewUserCases Robustness.MutatedPathTracedScene
                       Distributed.SplitRender Distributed.MpiRender IndependentReference.TestSuite
                       PROPERTIES TIMEOUT 7200)
endif()

if(RAYTRACER_BUILD_BENCH)
  add_subdirectory(bench)
endif()
