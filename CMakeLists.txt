cmake_minimum_required(VERSION 3.16)
project(raytracer VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(RAYTRACER_BUILD_TESTS "Build the GoogleTest suite" ON)
option(RAYTRACER_BUILD_BENCH "Build the benchmarks under tests/bench" ON)
option(RAYTRACER_NATIVE "Optimise for this machine's CPU (-march=native)" ON)
option(RAYTRACER_DOUBLE "Use double instead of float for Float" OFF)
# Sanitizer build for `make test-asan` / `make test-tsan`: "address,undefined"
# or "thread" (they cannot be combined); empty for none.
set(RAYTRACER_SANITIZE "" CACHE STRING "Sanitizers for every target: address,undefined or thread; empty for none")

include(third_party/dependencies.cmake)

# Release flags: -O3 rather than CMake's default -O2, and link-time
# optimisation where the toolchain has it (about 10% on small phong scenes:
# the integrator, the scene and the BVH inline across files).
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
include(CheckIPOSupported)
check_ipo_supported(RESULT RT_IPO_SUPPORTED OUTPUT RT_IPO_MESSAGE LANGUAGES CXX)
# Not under sanitizers: LTO would only slow their builds and blur their reports.
if(RT_IPO_SUPPORTED AND NOT RAYTRACER_SANITIZE AND NOT DEFINED CMAKE_INTERPROCEDURAL_OPTIMIZATION_RELEASE)
  set(CMAKE_INTERPROCEDURAL_OPTIMIZATION_RELEASE ON)
endif()

add_library(rt_options INTERFACE)
target_compile_options(rt_options INTERFACE -Wall -Wextra -Wpedantic)
# sqrt and friends never set errno here, so they inline to one instruction.
target_compile_options(rt_options INTERFACE -fno-math-errno)
if(RAYTRACER_NATIVE)
  target_compile_options(rt_options INTERFACE -march=native)
endif()
if(RAYTRACER_DOUBLE)
  target_compile_definitions(rt_options INTERFACE RAYTRACER_DOUBLE)
endif()
if(RAYTRACER_SANITIZE)
  # Every report is fatal (-fno-sanitize-recover), with whole stacks.
  set(RT_SANITIZE_FLAGS -fsanitize=${RAYTRACER_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g1)
  target_compile_options(rt_options INTERFACE ${RT_SANITIZE_FLAGS})
  target_link_options(rt_options INTERFACE ${RT_SANITIZE_FLAGS})
  message(STATUS "Sanitizers: ${RAYTRACER_SANITIZE}")
endif()

# --- the renderer library: one list per pipeline stage ---------------------
set(RT_CORE_SOURCES
  src/core/error.cpp
  src/core/input_file.cpp
  src/core/memory.cpp
)
set(RT_GEOMETRY_SOURCES
  src/geometry/sphere.cpp
  src/geometry/cylinder.cpp
  src/geometry/triangle.cpp
  src/geometry/polygon.cpp
  src/geometry/shape_sampling.cpp
)
# Image codecs and comparison: below scene/ (textures) and everything above.
set(RT_IMAGE_SOURCES
  src/image/image.cpp
  src/image/image_compare.cpp
  src/image/exr.cpp
  src/image/film.cpp
  src/image/film_file.cpp
)
set(RT_SCENE_SOURCES
  src/scene/camera.cpp
  src/scene/scene.cpp
  src/scene/texture.cpp
)
set(RT_ACCEL_SOURCES
  src/accel/sah_builder.cpp
  src/accel/bvh.cpp
)
set(RT_IO_SOURCES
  src/io/json_reader.cpp
  src/io/scene_loader.cpp
  src/io/obj_loader.cpp
  src/io/obj_text.cpp
  src/io/obj_validation.cpp
  src/io/mtl_validation.cpp
)
set(RT_RENDER_SOURCES
  src/render/sampler.cpp
  src/render/zsobol_sampler.cpp
  src/render/tonemap.cpp
  src/render/integrator.cpp
  src/render/binary_integrator.cpp
  src/render/phong_integrator.cpp
  src/render/bsdf.cpp
  src/render/light_bvh.cpp
  src/render/light_sampler.cpp
  src/render/path_integrator.cpp
  src/render/renderer.cpp
)
set(RT_CLI_SOURCES
  src/cli/options.cpp
  src/cli/output_file.cpp
  src/cli/film_render.cpp
  src/cli/mpi_render.cpp
  src/cli/run.cpp
)

add_library(raytracer_lib STATIC
  ${RT_CORE_SOURCES} ${RT_GEOMETRY_SOURCES} ${RT_IMAGE_SOURCES} ${RT_SCENE_SOURCES}
  ${RT_ACCEL_SOURCES} ${RT_IO_SOURCES} ${RT_RENDER_SOURCES} ${RT_CLI_SOURCES})
target_include_directories(raytracer_lib PUBLIC include)
target_compile_definitions(raytracer_lib PUBLIC
  RAYTRACER_VERSION="${PROJECT_VERSION}"
  RAYTRACER_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(raytracer_lib
  PUBLIC rt_options Threads::Threads
  PRIVATE nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader rt_stb OpenEXR::OpenEXR)

# MPI (Open MPI from Debian: libopenmpi-dev) when CMake finds it; the plain
# build needs none. Without it, a raytracer started by mpirun says so.
option(RAYTRACER_MPI "Build MPI support (mpirun -np N raytracer ...) when MPI is found" ON)
if(RAYTRACER_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
  if(MPI_CXX_FOUND)
    target_compile_definitions(raytracer_lib PRIVATE RAYTRACER_HAVE_MPI)
    target_link_libraries(raytracer_lib PRIVATE MPI::MPI_CXX)
    message(STATUS "MPI found: mpirun -np N raytracer ... shares renders between ranks")
  else()
    message(STATUS "MPI not found (install libopenmpi-dev for mpirun support); building without it")
  endif()
endif()

add_executable(raytracer src/main.cpp)
target_link_libraries(raytracer PRIVATE raytracer_lib)

# The linker writes a binary in small pieces, and until the kernel evicts
# them its page cache holds them as small pages, whose code runs slower (on
# an AMD CPU the TLB merges only contiguous pages). On this project's VM
# (EPYC Zen 2, Linux 6.18, ext4) a freshly linked raytracer took 703 ms on
# cornell_specular at 32 spp and a byte-identical copy of it 600 ms, as did
# the linked file itself once the page cache was dropped. So each timed
# program is rewritten in one sequential copy after linking: the binary a
# user runs straight after `make` is the fast one, and `make bench` compares
# like with like.
function(rt_rewrite_after_link target)
  add_custom_command(TARGET ${target} POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:${target}> $<TARGET_FILE:${target}>.copy
    COMMAND ${CMAKE_COMMAND} -E rename $<TARGET_FILE:${target}>.copy $<TARGET_FILE:${target}>
    VERBATIM)
endfunction()
rt_rewrite_after_link(raytracer)

# Image comparison tool used by the tests, `make testsuite` and by hand.
add_executable(imgdiff src/tools/imgdiff.cpp)
target_link_libraries(imgdiff PRIVATE raytracer_lib)

if(RAYTRACER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
