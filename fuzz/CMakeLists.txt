# libFuzzer targets for promanim's parsers of untrusted input (clang only). Two ways in:
#   - standalone, what scripts/fuzz.sh does:  CXX=clang++-14 cmake -S fuzz -B build-fuzz
#     (builds the core library from the parent folder with the fuzz instrumentation below);
#   - from the top level with -DPROMANIM_FUZZ=ON, which adds the same instrumentation to everything.
# Each target keeps to the public API (decode_audio, read_rig, parse_profile, schedule_from_json), as a user's file does.
cmake_minimum_required(VERSION 3.20)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(promanim_fuzz LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "fuzz/ needs clang (libFuzzer): CXX=clang++-14 cmake -S fuzz -B build-fuzz")
  endif()
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
  endif()
  # Coverage instrumentation for libFuzzer plus ASan/UBSan on every translation unit of the core;
  # UBSan findings abort so the fuzzer reports them as crashes.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  set(PROMANIM_BUILD_TESTS OFF CACHE BOOL "" FORCE)
  add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/.. promanim)
endif()

foreach(target fuzz_decode_audio fuzz_read_rig fuzz_parse_profile fuzz_read_schedule)
  add_executable(${target} ${target}.cpp fuzz_support.hpp)
  target_compile_options(${target} PRIVATE ${PROMANIM_WARNINGS})
  target_link_libraries(${target} PRIVATE promanim_core)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
# The schedule target bakes onto the bundled character, read from the source tree.
target_compile_definitions(fuzz_read_schedule PRIVATE PROMANIM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/..")
