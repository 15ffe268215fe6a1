# Fuzzing harnesses (issue 9). Every build makes each harness a corpus
# replay program and a test, so the committed corpora (and every crash
# found, added to them) are regression tests. With RAYTRACER_FUZZ (clang,
# libFuzzer; `make fuzz`) they are also libFuzzer programs.
option(RAYTRACER_FUZZ "Build the libFuzzer harnesses (needs clang and -DRAYTRACER_SANITIZE=address,undefined)" OFF)

set(RT_FUZZ_HARNESSES scene obj mtl image film)

add_library(rt_fuzz_support STATIC fuzz_support.cpp)
target_link_libraries(rt_fuzz_support PUBLIC raytracer_lib)

if(RAYTRACER_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "RAYTRACER_FUZZ needs clang (CXX=clang++-14; apt-get install clang-14 libclang-rt-14-dev)")
  endif()
  # Coverage for the fuzzer in everything the harnesses reach.
  target_compile_options(raytracer_lib PRIVATE -fsanitize=fuzzer-no-link)
  target_compile_options(rt_fuzz_support PRIVATE -fsanitize=fuzzer-no-link)
endif()

foreach(harness ${RT_FUZZ_HARNESSES})
  add_executable(replay_${harness} fuzz_${harness}.cpp replay_main.cpp)
  target_link_libraries(replay_${harness} PRIVATE rt_fuzz_support)
  add_test(NAME Fuzz.Replay.${harness}
           COMMAND replay_${harness} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${harness})
  if(RAYTRACER_FUZZ)
    add_executable(fuzz_${harness} fuzz_${harness}.cpp)
    target_link_libraries(fuzz_${harness} PRIVATE rt_fuzz_support)
    target_compile_options(fuzz_${harness} PRIVATE -fsanitize=fuzzer)
    target_link_options(fuzz_${harness} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
