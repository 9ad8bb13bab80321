cmake_minimum_required(VERSION 3.20)
project(promanim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(PROMANIM_BUILD_TESTS "Build the Catch2 test suite" ON)
option(PROMANIM_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
# Unity build: each stage folder compiles as one translation unit (promanim_unity_groups() below), so
# the heavy headers (nlohmann/json, CLI11, Catch2, tinygltf) and their template instantiations are
# compiled once per stage instead of once per file. A build from scratch, which is what the quick start
# and CI do (twice: normal and sanitizer), then takes about half the CPU time (docs/performance.md,
# "Build time"). For editing and rebuilding one file at a time, configure with -DPROMANIM_UNITY_BUILD=OFF.
option(PROMANIM_UNITY_BUILD "Compile each stage folder as one translation unit" ON)

# Debug information in the optimised build (RelWithDebInfo, what scripts/build.sh configures): line
# tables (-g1) by default, which is what backtraces, perf and the sanitizers' reports use. Full -g
# (locals and types, for stepping through optimised code in gdb) made every file about 40 % slower to
# compile (GCC's variable tracking at -O2; docs/performance.md, "Build time") and changes no code.
set(PROMANIM_DEBUG_INFO lines CACHE STRING "Debug information of RelWithDebInfo builds: lines (-g1) or full (-g)")
set_property(CACHE PROMANIM_DEBUG_INFO PROPERTY STRINGS lines full)
if(PROMANIM_DEBUG_INFO STREQUAL "lines")
  add_compile_options($<$<CONFIG:RelWithDebInfo>:-g1>)
elseif(NOT PROMANIM_DEBUG_INFO STREQUAL "full")
  message(FATAL_ERROR "PROMANIM_DEBUG_INFO is lines or full, not '${PROMANIM_DEBUG_INFO}'")
endif()

# Every dependency is a Debian package (scripts/setup.sh installs them).
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(glm REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
# libmeshoptimizer-dev: the reference decoder for EXT_meshopt_compression animation data.
find_package(meshoptimizer REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SNDFILE REQUIRED IMPORTED_TARGET sndfile)
pkg_check_modules(SAMPLERATE REQUIRED IMPORTED_TARGET samplerate)
# nettle-dev: SHA-256 for the batch side-car manifests (6x the former hand-written one, docs/batch.md).
pkg_check_modules(NETTLE REQUIRED IMPORTED_TARGET nettle)
# libmimalloc-dev: the executables' allocator (src/common/allocator.cpp; not under the sanitizers).
if(NOT PROMANIM_SANITIZE AND NOT PROMANIM_FUZZ)
  find_package(mimalloc 2.0 REQUIRED CONFIG)
endif()
# zlib1g-dev: the watchable review page (--report-media) embeds the model deflate-compressed.
find_package(ZLIB REQUIRED)
# The phonetic and transcript lip sync (src/phones/): Debian's pocketsphinx 0.8+5prealpha and eSpeak NG.
# Debian's pocketsphinx.pc lists /usr/include/sphinxbase, which the packages do not create (the headers
# are under the multiarch folder), and an imported target refuses a missing folder: keep those that exist.
pkg_check_modules(POCKETSPHINX REQUIRED pocketsphinx)
set(PROMANIM_POCKETSPHINX_INCLUDES "")
foreach(dir IN LISTS POCKETSPHINX_INCLUDE_DIRS)
  if(IS_DIRECTORY "${dir}")
    list(APPEND PROMANIM_POCKETSPHINX_INCLUDES "${dir}")
  endif()
endforeach()
add_library(promanim_pocketsphinx INTERFACE)
target_include_directories(promanim_pocketsphinx SYSTEM INTERFACE ${PROMANIM_POCKETSPHINX_INCLUDES})
target_link_libraries(promanim_pocketsphinx INTERFACE ${POCKETSPHINX_LINK_LIBRARIES})
pkg_check_modules(ESPEAKNG REQUIRED IMPORTED_TARGET espeak-ng)

# Warnings apply to the project's own code only; third-party headers are included as SYSTEM.
set(PROMANIM_WARNINGS -Wall -Wextra -Wshadow -Wpedantic -Wconversion -Wno-sign-conversion
    -Wnon-virtual-dtor -Woverloaded-virtual)

if(PROMANIM_SANITIZE)
  # -O1 -g1 after the build type's -O2 -g: the optimisation AddressSanitizer recommends, and line tables
  # are all its stack traces need. The sanitizer build compiles in far less time this way, which keeps
  # the README's test command (both builds, on a fresh CI machine) short.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
                      $<$<NOT:$<CONFIG:Debug>>:-O1> -g1)
  add_link_options(-fsanitize=address,undefined)
endif()

option(PROMANIM_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; scripts/fuzz.sh builds them standalone)" OFF)
if(PROMANIM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Gives every source of TARGET whose folder is FOLDER/... the unity group of that folder, so one stage's
# files share a translation unit and never another stage's (names private to a stage may repeat
# across stages). Sources with their own COMPILE_OPTIONS (the -O3 signal loops) stay separate, as CMake
# keeps them; so does anything listed in SKIP_UNITY_BUILD_INCLUSION.
function(promanim_unity_groups target)
  if(NOT PROMANIM_UNITY_BUILD)
    return()
  endif()
  set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  get_target_property(sources ${target} SOURCES)
  foreach(source IN LISTS sources)
    # Generated sources (absolute paths into the build tree, e.g. the embedded three.js) stay separate.
    if(IS_ABSOLUTE "${source}")
      continue()
    endif()
    get_filename_component(folder "${source}" DIRECTORY)
    if(folder STREQUAL "")
      set(folder "${target}")
    endif()
    string(MAKE_C_IDENTIFIER "${target}_${folder}" group)
    set_source_files_properties("${source}" TARGET_DIRECTORY ${target} PROPERTIES UNITY_GROUP "${group}")
  endforeach()
endfunction()

add_subdirectory(src)
add_subdirectory(rigs/generator)
# Benchmarks measure the normal build; under the sanitizers they would measure the sanitizers, so the
# sanitizer build (CI's second pass) spends no time compiling them.
if(NOT PROMANIM_SANITIZE)
  add_subdirectory(bench)
endif()
if(PROMANIM_FUZZ)
  add_subdirectory(fuzz)
endif()

if(PROMANIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
