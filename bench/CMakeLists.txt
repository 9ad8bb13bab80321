# Benchmark drivers (bench/bench_analysis.sh, bench/bench_ratios.sh, the library A/Bs of issue 15).
# Added from the top-level CMakeLists.txt with add_subdirectory(bench).
add_executable(promanim_analysis_bench analysis_bench.cpp)
target_compile_options(promanim_analysis_bench PRIVATE ${PROMANIM_WARNINGS})
target_link_libraries(promanim_analysis_bench PRIVATE promanim_allocator promanim_core)

# ---- Library A/Bs (bench/bench_libraries.sh) ---------------------------------------------------
# Each library is optional here: a missing one only drops its A/B.
pkg_check_modules(FFTW3F QUIET IMPORTED_TARGET fftw3f)
pkg_check_modules(JEMALLOC QUIET IMPORTED_TARGET jemalloc)

if(FFTW3F_FOUND)
  # LaneFft against FFTW 3 (single precision, many transforms per plan, estimate-mode plans).
  add_executable(promanim_fft_bench fft_bench.cpp)
  target_include_directories(promanim_fft_bench PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_compile_options(promanim_fft_bench PRIVATE ${PROMANIM_WARNINGS})
  target_link_libraries(promanim_fft_bench PRIVATE promanim_core Eigen3::Eigen PkgConfig::FFTW3F)
endif()

# The former hand-written SHA-256 (kept in the bench as the baseline) against nettle's.
add_executable(promanim_sha256_bench sha256_bench.cpp)
target_compile_options(promanim_sha256_bench PRIVATE ${PROMANIM_WARNINGS})
target_link_libraries(promanim_sha256_bench PRIVATE promanim_core)

# The whole command with other allocators in place of promanim's (mimalloc with large OS pages,
# src/common/allocator.cpp): the hand-written huge-page operator new it replaced (huge_page_new.cpp,
# kept here as the baseline), glibc malloc alone, mimalloc with its defaults (configured by the
# environment in the bench) and jemalloc (a linked shared allocator replaces malloc for the whole
# process). Never under the sanitizers, whose own allocator must stay in charge.
if(NOT PROMANIM_SANITIZE AND NOT PROMANIM_FUZZ)
  set(promanim_cli_libs promanim_cli promanim_core CLI11::CLI11 nlohmann_json::nlohmann_json)
  add_executable(promanim_with_huge_page_new huge_page_new.cpp)
  target_compile_options(promanim_with_huge_page_new PRIVATE ${PROMANIM_WARNINGS})
  target_link_libraries(promanim_with_huge_page_new PRIVATE ${promanim_cli_libs})
  add_executable(promanim_with_malloc)
  target_link_libraries(promanim_with_malloc PRIVATE ${promanim_cli_libs})
  add_executable(promanim_with_mimalloc)
  target_link_libraries(promanim_with_mimalloc PRIVATE mimalloc ${promanim_cli_libs})
  if(JEMALLOC_FOUND)
    add_executable(promanim_with_jemalloc)
    target_link_libraries(promanim_with_jemalloc PRIVATE PkgConfig::JEMALLOC ${promanim_cli_libs})
  endif()
endif()
