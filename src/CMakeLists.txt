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
# plus the profile, the pipeline that chains them, and the command line.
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
  profile/profile.cpp
  profile/json_reader.cpp
  profile/character_set.cpp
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
target_include_directories(promanim_core PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
promanim_unity_groups(promanim_core)
target_compile_options(promanim_core PRIVATE ${PROMANIM_WARNINGS})
target_compile_definitions(promanim_core PUBLIC PROMANIM_VERSION="${PROJECT_VERSION}")
target_link_libraries(promanim_core
  # nettle: promanim/batch.hpp's Sha256 holds nettle's sha256_ctx.
  PUBLIC glm::glm PkgConfig::NETTLE
  PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json Eigen3::Eigen PkgConfig::SNDFILE PkgConfig::SAMPLERATE
          ZLIB::ZLIB  # the watchable review page compresses the model it embeds
          promanim_pocketsphinx PkgConfig::ESPEAKNG
          # Only gltf/meshopt_views.cpp includes meshoptimizer.h (whose API macro defaults to nothing), so
          # the library is linked without its usage requirements: they would change every file's flags.
          $<LINK_ONLY:meshoptimizer::meshoptimizer>)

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
target_include_directories(promanim_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
promanim_unity_groups(promanim_cli)
target_link_libraries(promanim_cli PRIVATE promanim_core CLI11::CLI11 nlohmann_json::nlohmann_json)

add_executable(promanim)
target_link_libraries(promanim PRIVATE promanim_cli promanim_allocator promanim_core CLI11::CLI11 nlohmann_json::nlohmann_json)
