# three.js for the watchable review page's 3D panel (--report-media): the ES module files from the
# repository's node_modules (package-lock.json; scripts/setup.sh runs npm ci), gzip-compressed into
# promanim at build time by report/embed_threejs.cmake, so the page needs no network and no installed
# files. Without them promanim still builds and the page says the 3D panel is unavailable; run cmake
# again (scripts/build.sh) after npm ci.
set(PROMANIM_THREE_DIR "${PROJECT_SOURCE_DIR}/node_modules/three" CACHE PATH
    "three.js npm package whose modules the review page's 3D panel embeds")
# In an order where each file's imports come before it.
set(PROMANIM_THREE_FILES build/three.core.js build/three.module.js examples/jsm/utils/BufferGeometryUtils.js
    examples/jsm/utils/SkeletonUtils.js examples/jsm/loaders/GLTFLoader.js examples/jsm/controls/OrbitControls.js)
set(PROMANIM_THREE_FOUND TRUE)
set(PROMANIM_THREE_DEPENDS "${PROMANIM_THREE_DIR}/package.json")
foreach(file IN LISTS PROMANIM_THREE_FILES)
  if(NOT EXISTS "${PROMANIM_THREE_DIR}/${file}")
    set(PROMANIM_THREE_FOUND FALSE)
  endif()
  list(APPEND PROMANIM_THREE_DEPENDS "${PROMANIM_THREE_DIR}/${file}")
endforeach()
if(PROMANIM_THREE_FOUND AND EXISTS "${PROMANIM_THREE_DIR}/package.json")
  string(REPLACE ";" "|" three_modules "${PROMANIM_THREE_FILES}")
  set(PROMANIM_THREE_SOURCE ${CMAKE_CURRENT_BINARY_DIR}/threejs_bundle.cpp)
  add_custom_command(OUTPUT ${PROMANIM_THREE_SOURCE}
    COMMAND ${CMAKE_COMMAND} -DTHREE_DIR=${PROMANIM_THREE_DIR} -DMODULES=${three_modules} -DOUT=${PROMANIM_THREE_SOURCE}
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/threejs_gz -P ${CMAKE_CURRENT_SOURCE_DIR}/report/embed_threejs.cmake
    DEPENDS ${PROMANIM_THREE_DEPENDS} ${CMAKE_CURRENT_SOURCE_DIR}/report/embed_threejs.cmake
    COMMENT "Embedding three.js from ${PROMANIM_THREE_DIR} for the review page's 3D panel"
    VERBATIM)
  message(STATUS "Review page 3D panel: three.js from ${PROMANIM_THREE_DIR}")
else()
  set(PROMANIM_THREE_SOURCE report/threejs_absent.cpp)
  message(STATUS "Review page 3D panel: unavailable (no three.js in ${PROMANIM_THREE_DIR}; run scripts/setup.sh, "
                 "which runs npm ci, then cmake again)")
endif()

# The core library: one folder per pipeline stage (decode -> analysis -> schedule -> bake -> gltf),
# plus the profile, the pipeline that chains them, and the command line. The stages around the
# pipeline that a run passes through briefly (reading the profile, mapping a rig, the batch runner, the
# review page) are an object library of their own, promanim_core_cold, only so the sanitizer build can
# compile them with its own flags (below); promanim_core contains its objects, in both builds.
add_library(promanim_core STATIC
  common/error.cpp
  common/parallel.cpp
  common/random.cpp
  common/temp_files.cpp
  common/test_hooks.cpp
  decode/decode_audio.cpp
  analysis/contour.cpp
  analysis/rms_envelope.cpp
  analysis/analyse_speech.cpp
  analysis/dsp.cpp
  analysis/lane_fft.cpp
  analysis/vowel_filter.cpp
  analysis/intensity.cpp
  analysis/track_pitch.cpp
  analysis/detect_vowels.cpp
  analysis/tag_vowels.cpp
  analysis/voice_quality.cpp
  analysis/tag_emotion.cpp
  analysis/tag_prominence.cpp
  analysis/group_vowels.cpp
  analysis/export_tags.cpp
  analysis/formants.cpp
  analysis/band_levels.cpp
  schedule/schedule.cpp
  schedule/lipsync.cpp
  schedule/mouth_curves.cpp
  schedule/lipsync_phones.cpp
  phones/decoder.cpp
  phones/phone_inventory.cpp
  phones/recognise_phones.cpp
  phones/align_transcript.cpp
  schedule/rhubarb.cpp
  schedule/blinks.cpp
  schedule/breaths.cpp
  schedule/gestures.cpp
  schedule/face.cpp
  schedule/gaze.cpp
  schedule/procedural_head.cpp
  schedule/schedule_json.cpp
  motion/pose.cpp
  motion/base_layer.cpp
  motion/gesture_library.cpp
  motion/clip_swings.cpp
  bake/tracks.cpp
  bake/bake.cpp
  bake/reduce_keys.cpp
  gltf/glb_container.cpp
  gltf/read_rig.cpp
  gltf/meshopt_views.cpp
  gltf/write_gltf.cpp
  gltf/write_vrma.cpp
  pipeline/run_pipeline.cpp
  $<TARGET_OBJECTS:promanim_core_cold>
)
add_library(promanim_core_cold OBJECT
  profile/profile.cpp
  profile/json_reader.cpp
  profile/character_set.cpp
  report/render_report.cpp
  report/report_media.cpp
  report/report_player.cpp
  ${PROMANIM_THREE_SOURCE}
  batch/sha256.cpp
  batch/manifest.cpp
  batch/run_batch.cpp
  rigmap/conventions.cpp
  rigmap/map_roles.cpp
  rigmap/make_profile.cpp
  rigmap/describe_rig.cpp
)
set(PROMANIM_CORE_PRIVATE_LIBRARIES
  TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json Eigen3::Eigen PkgConfig::SNDFILE PkgConfig::SAMPLERATE
  ZLIB::ZLIB  # the watchable review page compresses the model it embeds
  promanim_pocketsphinx PkgConfig::ESPEAKNG
  # Only gltf/meshopt_views.cpp includes meshoptimizer.h (whose API macro defaults to nothing), so
  # the library is linked without its usage requirements: they would change every file's flags.
  $<LINK_ONLY:meshoptimizer::meshoptimizer>)
foreach(target promanim_core promanim_core_cold)
  target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  promanim_unity_groups(${target})
  target_compile_options(${target} PRIVATE ${PROMANIM_WARNINGS})
  target_compile_definitions(${target} PUBLIC PROMANIM_VERSION="${PROJECT_VERSION}")
endforeach()
# nettle: promanim/batch.hpp's Sha256 holds nettle's sha256_ctx.
target_link_libraries(promanim_core PUBLIC glm::glm PkgConfig::NETTLE PRIVATE ${PROMANIM_CORE_PRIVATE_LIBRARIES})
target_link_libraries(promanim_core_cold PUBLIC glm::glm PkgConfig::NETTLE PRIVATE ${PROMANIM_CORE_PRIVATE_LIBRARIES})
if(PROMANIM_SANITIZE)
  # The sanitizer build compiles these stages and the command line at -O0 instead of -O1: the
  # instrumented nlohmann/json and CLI11 templates they instantiate compiled in 63 % of the time (about
  # 45 CPU seconds less in scripts/test.sh), and they run for milliseconds in each test. The sanitizers
  # check -O0 code as fully as -O1 code. The pipeline's stages keep -O1: -O0 everywhere made the suite
  # slower by more than it saved (docs/performance.md, "Build time").
  target_compile_options(promanim_core_cold PRIVATE -O0)
endif()

# The analysis stage's signal loops are worth -O3 (loop vectorization and unrolling; no change to
# floating-point semantics, so the output is the same bits as at -O2); docs/analysis.md "Speed" has
# the figures. Debug builds keep their -O0.
if(NOT CMAKE_BUILD_TYPE STREQUAL "Debug")
  set_source_files_properties(
    analysis/rms_envelope.cpp analysis/dsp.cpp analysis/lane_fft.cpp analysis/vowel_filter.cpp analysis/intensity.cpp
    analysis/track_pitch.cpp analysis/tag_vowels.cpp analysis/voice_quality.cpp analysis/formants.cpp
    analysis/band_levels.cpp analysis/analyse_speech.cpp
    PROPERTIES COMPILE_OPTIONS -O3)
endif()

# The executables' allocator: mimalloc with large OS pages (common/allocator.cpp says why): linked
# into the executables, never part of the library, and left out under the sanitizers.
if(PROMANIM_SANITIZE OR PROMANIM_FUZZ)
  add_library(promanim_allocator INTERFACE)
else()
  add_library(promanim_allocator OBJECT common/allocator.cpp)
  target_compile_options(promanim_allocator PRIVATE ${PROMANIM_WARNINGS})
  target_compile_definitions(promanim_allocator PRIVATE PROMANIM_USE_MIMALLOC)
  # PUBLIC: whatever links the allocator links libmimalloc, whose malloc then serves the whole process.
  target_link_libraries(promanim_allocator PUBLIC mimalloc)
endif()

# The command line as an object library: promanim links it with the allocator above, and bench/
# links the same objects with other allocators for the allocator A/B (bench/bench_allocators.sh).
add_library(promanim_cli OBJECT
  cli/main.cpp
  cli/animate_command.cpp
  cli/analyze_command.cpp
  cli/bake_command.cpp
  cli/batch_command.cpp
  cli/reference_profile_command.cpp
  cli/inspect_command.cpp
  cli/init_profile_command.cpp
)
# The command line is parsed once per run and the commands only hand their options to the pipeline,
# while CLI11's templates are most of what these files compile: -O1 (after the build type's -O2) builds
# them in about two thirds of the time. One flag for the whole target keeps main.cpp in its unity group.
target_compile_options(promanim_cli PRIVATE ${PROMANIM_WARNINGS} $<$<NOT:$<CONFIG:Debug>>:-O1>)
if(PROMANIM_SANITIZE)
  target_compile_options(promanim_cli PRIVATE -O0)  # as promanim_core_cold above
endif()
target_include_directories(promanim_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
promanim_unity_groups(promanim_cli)
target_link_libraries(promanim_cli PRIVATE promanim_core CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(promanim)
target_link_libraries(promanim PRIVATE promanim_cli promanim_allocator promanim_core CLI11::CLI11 nlohmann_json::nlohmann_json)
