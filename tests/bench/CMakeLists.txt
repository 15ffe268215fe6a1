# Benchmarks, run by `make bench` (run.sh). The ray-throughput benchmark
# and, when Embree 3 is installed (libembree-dev), the same rays through
# Embree for comparison; the build never needs Embree.

add_library(rt_bench_rays STATIC ray_sets.cpp)
target_link_libraries(rt_bench_rays PUBLIC raytracer_lib)

add_executable(ray_bench ray_bench.cpp)
target_link_libraries(ray_bench PRIVATE rt_bench_rays)
rt_rewrite_after_link(ray_bench)

# Writes the displaced subdivided spheres that meshes.sh benchmarks.
add_executable(make_sphere_mesh make_sphere_mesh.cpp)
target_link_libraries(make_sphere_mesh PRIVATE rt_options)

find_package(embree 3 QUIET)
if(embree_FOUND)
  add_executable(embree_bench embree_bench.cpp)
  target_link_libraries(embree_bench PRIVATE rt_bench_rays embree)
  rt_rewrite_after_link(embree_bench)
endif()
