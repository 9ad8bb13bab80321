# The core library: one folder per pipeline stage (decode -> analysis -> schedule -> bake -> gltf),
# plus the profile, the pipeline that chains them, and the command line.
add_library(promanim_core STATIC
  common/error.cpp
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
  schedule/schedule.cpp
  schedule/lipsync.cpp
  schedule/lipsync_phones.cpp
  phones/decoder.cpp
  phones/phone_inventory.cpp
  phones/recognise_phones.cpp
  phones/align_transcript.cpp
  schedule/rhubarb.cpp
  schedule/blinks.cpp
  schedule/gestures.cpp
  schedule/face.cpp
  schedule/gaze.cpp
  schedule/procedural_head.cpp
  schedule/schedule_json.cpp
  motion/pose.cpp
  motion/base_layer.cpp
  motion/gesture_library.cpp
  bake/tracks.cpp
  bake/bake.cpp
  bake/reduce_keys.cpp
  gltf/glb_container.cpp
  gltf/read_rig.cpp
  gltf/meshopt_views.cpp
  gltf/write_gltf.cpp
  pipeline/run_pipeline.cpp
  report/render_report.cpp
  batch/sha256.cpp
  batch/manifest.cpp
  batch/run_batch.cpp
  rigmap/conventions.cpp
  rigmap/map_roles.cpp
  rigmap/make_profile.cpp
  rigmap/describe_rig.cpp
)
target_include_directories(promanim_core PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(promanim_core PRIVATE ${PROMANIM_WARNINGS})
target_compile_definitions(promanim_core PUBLIC PROMANIM_VERSION="${PROJECT_VERSION}")
target_link_libraries(promanim_core
  PUBLIC glm::glm
  PRIVATE TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json Eigen3::Eigen PkgConfig::SNDFILE PkgConfig::SAMPLERATE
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

# Large blocks on transparent huge pages (common/huge_page_new.cpp says why): linked into the
# executables, never part of the library.
add_library(promanim_allocator OBJECT common/huge_page_new.cpp)
target_compile_options(promanim_allocator PRIVATE ${PROMANIM_WARNINGS})

add_executable(promanim
  cli/main.cpp
  cli/animate_command.cpp
  cli/analyze_command.cpp
  cli/bake_command.cpp
  cli/batch_command.cpp
  cli/reference_profile_command.cpp
  cli/inspect_command.cpp
  cli/init_profile_command.cpp
)
target_compile_options(promanim PRIVATE ${PROMANIM_WARNINGS})
target_include_directories(promanim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(promanim PRIVATE promanim_allocator promanim_core CLI11::CLI11 nlohmann_json::nlohmann_json)
