find_package(Catch2 2 REQUIRED)
include(Catch)

# Catch2's implementation as Debian compiled it (libCatch2WithMain.a, one object), with its main renamed
# promanim_catch2_main so test_main.cpp's main can run the session and then report skips (Catch2 2.13
# has none). Compiling the implementation in test_main.cpp (CATCH_CONFIG_RUNNER) took about 14 CPU
# seconds in each of scripts/test.sh's two builds.
set(PROMANIM_CATCH2_LIBRARY ${CMAKE_CURRENT_BINARY_DIR}/libpromanim_catch2.a)
add_custom_command(OUTPUT ${PROMANIM_CATCH2_LIBRARY}
  COMMAND ${CMAKE_OBJCOPY} --redefine-sym main=promanim_catch2_main $<TARGET_FILE:Catch2::Catch2WithMain>
          ${PROMANIM_CATCH2_LIBRARY}
  DEPENDS $<TARGET_FILE:Catch2::Catch2WithMain>
  COMMENT "Catch2's compiled implementation with its main renamed"
  VERBATIM)
add_custom_target(promanim_catch2_library DEPENDS ${PROMANIM_CATCH2_LIBRARY})

# The test code itself is not where the suite spends its time (promanim_core and the promanim it
# spawns keep the project's flags): -O1 with line tables builds it in about 60 % of the CPU time of
# -O2 -g, and Catch2's expression templates are most of what it compiles.
set(PROMANIM_TEST_CODE_FLAGS "$<$<NOT:$<CONFIG:Debug>>:-O1;-g1>")

# Settings of every test runner's code: include folders, flags, where the project's files and
# executables are. Under the sanitizers the sanitizers check promanim (promanim_core, the promanim
# processes the tests start), which stays instrumented; the test code itself is compiled without
# them, which halves the sanitizer build's compile time for it (instrumented Catch2 assertions were
# 285 of its 809 CPU seconds). The runner still links the sanitizer runtimes, so in-process calls into
# promanim_core are checked as before. Tests that must know the build they are in read
# PROMANIM_SANITIZER_BUILD, not __SANITIZE_ADDRESS__.
function(promanim_test_code target)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${target} PRIVATE ${PROMANIM_WARNINGS} ${PROMANIM_TEST_CODE_FLAGS})
  if(PROMANIM_SANITIZE)
    target_compile_options(${target} PRIVATE -fno-sanitize=all)
    target_compile_definitions(${target} PRIVATE PROMANIM_SANITIZER_BUILD=1)
  endif()
  target_compile_definitions(${target} PRIVATE
    PROMANIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PROMANIM_EXE="$<TARGET_FILE:promanim>"
    PROMANIM_MAKE_RIG_EXE="$<TARGET_FILE:promanim-make-rig>")
endfunction()

# The runner (main, the skip listener) and the helpers every test file uses, shared by both runners.
add_library(promanim_test_runner OBJECT test_main.cpp test_support.cpp)
promanim_test_code(promanim_test_runner)
target_link_libraries(promanim_test_runner PUBLIC promanim_core Catch2::Catch2 nlohmann_json::nlohmann_json)

# One test file per stage, one runner for them all. Tests find the project's files through
# PROMANIM_SOURCE_DIR and the executable through PROMANIM_EXE; ../shared (third-party rigs, corpus)
# is optional and tests that need it skip when it is absent.
add_executable(promanim_tests
  test_decode.cpp
  test_analysis.cpp
  test_profile.cpp
  test_schedule.cpp
  test_bake.cpp
  test_gltf.cpp
  test_cli.cpp
  test_batch.cpp
  test_rigmap.cpp
  test_phones.cpp
  test_bad_input.cpp
  motion_figures.cpp
)
promanim_test_code(promanim_tests)
# Unity build (PROMANIM_UNITY_BUILD): the stage test files in three translation units of about equal
# compile time, so both cores stay busy.
if(PROMANIM_UNITY_BUILD)
  set_target_properties(promanim_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_MODE GROUP)
  set_source_files_properties(test_decode.cpp test_analysis.cpp test_profile.cpp test_schedule.cpp
                              PROPERTIES UNITY_GROUP tests_signal)
  set_source_files_properties(test_bake.cpp test_gltf.cpp test_rigmap.cpp motion_figures.cpp
                              PROPERTIES UNITY_GROUP tests_rig)
  set_source_files_properties(test_cli.cpp test_batch.cpp test_phones.cpp test_bad_input.cpp
                              PROPERTIES UNITY_GROUP tests_command)
endif()
# meshoptimizer: test_gltf.cpp encodes compressed animations to check the reader decodes them (linked
# only, as in src/: the header needs none of the target's definitions).
target_link_libraries(promanim_tests PRIVATE promanim_test_runner ${PROMANIM_CATCH2_LIBRARY} promanim_allocator
  promanim_core Catch2::Catch2 nlohmann_json::nlohmann_json Eigen3::Eigen ZLIB::ZLIB
  $<LINK_ONLY:meshoptimizer::meshoptimizer>)
# The tests run promanim and the rig generator, so building promanim_tests builds them. With Ninja the
# dependency is on the link only (LINK_DEPENDS), so the suite's files compile beside promanim's
# instead of after its link; other generators order the whole target after them.
add_dependencies(promanim_tests promanim_catch2_library)
if(CMAKE_GENERATOR MATCHES "Ninja")
  set_property(TARGET promanim_tests APPEND PROPERTY LINK_DEPENDS $<TARGET_FILE:promanim> $<TARGET_FILE:promanim-make-rig>)
else()
  add_dependencies(promanim_tests promanim promanim-make-rig)
endif()

# The cases tagged [normal-build] measure the normal build itself (its allocator, its memory over 10
# hours of audio), which the sanitizers' allocator and shadow memory would make meaningless: their own
# small runner, in the normal build only. scripts/test.sh builds just it and promanim in build/ (the
# clients need only promanim), instead of the whole suite, which it runs under the sanitizers.
if(NOT PROMANIM_SANITIZE)
  add_executable(promanim_normal_build_tests test_normal_build.cpp)
  promanim_test_code(promanim_normal_build_tests)
  target_link_libraries(promanim_normal_build_tests PRIVATE promanim_test_runner ${PROMANIM_CATCH2_LIBRARY}
    promanim_allocator promanim_core Catch2::Catch2)
  add_dependencies(promanim_normal_build_tests promanim_catch2_library)
  if(CMAKE_GENERATOR MATCHES "Ninja")
    set_property(TARGET promanim_normal_build_tests APPEND PROPERTY LINK_DEPENDS $<TARGET_FILE:promanim>)
  else()
    add_dependencies(promanim_normal_build_tests promanim)
  endif()
endif()

# The motion figures of one output, for scripts/motion_figures.sh (the same code the [rigmap] motion
# test asserts on). A tool of the normal build: the sanitizer build does not compile it.
if(NOT PROMANIM_SANITIZE)
add_executable(promanim-motion-figures motion_figures_main.cpp motion_figures.cpp)
target_include_directories(promanim-motion-figures PRIVATE ${PROJECT_SOURCE_DIR}/src ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(promanim-motion-figures PRIVATE ${PROMANIM_WARNINGS} ${PROMANIM_TEST_CODE_FLAGS})
target_link_libraries(promanim-motion-figures PRIVATE promanim_core nlohmann_json::nlohmann_json)
endif()

# --warn NoTests: a ctest entry whose filter matches no test case fails instead of passing silently
# (a ';' in a test name splits it into entries that match nothing: four tests went unrun that way).
# Under the sanitizers, LeakSanitizer skips pocketsphinx's own leaks (tests/lsan.supp lists and
# explains each; none is promanim's), in the test runner and in the promanim processes it starts.
set(PROMANIM_TEST_PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
if(PROMANIM_SANITIZE)
  list(APPEND PROMANIM_TEST_PROPERTIES ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endif()
# Every case of promanim_tests, in both builds; the [normal-build] runner's in the normal build, with
# the label normal_build, so scripts/test.sh can run them there beside the client tests.
catch_discover_tests(promanim_tests
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
  EXTRA_ARGS --warn NoTests
  PROPERTIES ${PROMANIM_TEST_PROPERTIES})
if(NOT PROMANIM_SANITIZE)
  catch_discover_tests(promanim_normal_build_tests
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    EXTRA_ARGS --warn NoTests
    PROPERTIES ${PROMANIM_TEST_PROPERTIES} LABELS normal_build)
endif()

find_program(PROMANIM_NODE node)
if(NOT PROMANIM_SANITIZE)
  # The review page (--report) in a real browser: Debian chromium driven by playwright-core from
  # package-lock.json. Skipped (77) when node, chromium or node_modules/playwright-core is missing. A
  # client test like those below: the normal build only.
  if(PROMANIM_NODE)
    add_test(NAME report_in_chromium
      COMMAND ${PROMANIM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/test_report.mjs $<TARGET_FILE:promanim> ${PROJECT_SOURCE_DIR})
  else()
    add_test(NAME report_in_chromium COMMAND sh -c "echo 'SKIPPED (tool: node): node is missing'; exit 77")
  endif()
  set_tests_properties(report_in_chromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS "clients;browser;batch")
endif()

# Real clients on the example's output: Debian's Blender imports it headless (tests/blender_test.sh,
# which also writes Blender's samples), then three.js GLTFLoader + three-vrm in chromium plays the same
# files and compares with Blender and the schedule (tests/test_threejs.mjs, after Blender: a fixture).
# They test the file, not promanim's memory safety: registered in the normal build only, not again
# under the sanitizers (PROMANIM_SANITIZE, scripts/test.sh's second run). Missing tools skip (77).
if(NOT PROMANIM_SANITIZE)
  set(PROMANIM_CLIENT_WORK ${CMAKE_CURRENT_BINARY_DIR}/clients)
  add_test(NAME blender_import
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/blender_test.sh $<TARGET_FILE:promanim> ${PROJECT_SOURCE_DIR} ${PROMANIM_CLIENT_WORK})
  set_tests_properties(blender_import PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 LABELS "clients;blender"
    FIXTURES_SETUP client_files)
  if(PROMANIM_NODE)
    add_test(NAME threejs_in_chromium
      COMMAND ${PROMANIM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/test_threejs.mjs $<TARGET_FILE:promanim> ${PROJECT_SOURCE_DIR} ${PROMANIM_CLIENT_WORK})
  else()
    add_test(NAME threejs_in_chromium COMMAND sh -c "echo 'SKIPPED (tool: node): node is missing'; exit 77")
  endif()
  set_tests_properties(threejs_in_chromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "clients;browser"
    FIXTURES_REQUIRED client_files)
  # The .vrma output played by @pixiv/three-vrm-animation on Godette (VRM 0.x) and rigs/pim.vrm (VRM 1.0).
  if(PROMANIM_NODE)
    add_test(NAME vrma_in_chromium
      COMMAND ${PROMANIM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/test_vrma.mjs $<TARGET_FILE:promanim> ${PROJECT_SOURCE_DIR} ${PROMANIM_CLIENT_WORK})
  else()
    add_test(NAME vrma_in_chromium COMMAND sh -c "echo 'SKIPPED (tool: node): node is missing'; exit 77")
  endif()
  set_tests_properties(vrma_in_chromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "clients;browser")
  # The watchable review page (--report-media): plays, seeks, and its three.js panel shows the output's
  # pose at the time shown, against three.js loading the file itself (tests/test_report_media.mjs).
  if(PROMANIM_NODE)
    add_test(NAME report_media_in_chromium
      COMMAND ${PROMANIM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/test_report_media.mjs $<TARGET_FILE:promanim> ${PROJECT_SOURCE_DIR} ${PROMANIM_CLIENT_WORK})
  else()
    add_test(NAME report_media_in_chromium COMMAND sh -c "echo 'SKIPPED (tool: node): node is missing'; exit 77")
  endif()
  set_tests_properties(report_media_in_chromium PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS "clients;browser")
endif()
