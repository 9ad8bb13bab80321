#!/usr/bin/env bash
# Library A/Bs of issue 15, each pair in the same run, alternating, medians (docs/performance.md):
#   FFT:       LaneFft against FFTW 3 (build/bench/promanim_fft_bench, when libfftw3-dev is present)
#   SHA-256:   the former hand-written one against nettle (build/bench/promanim_sha256_bench)
#   allocator: the whole animate command and `promanim analyze` on a MINUTES-long 16 kHz file with
#              promanim's own (mimalloc, large OS pages: src/common/allocator.cpp), the hand-written
#              huge-page operator new it replaced (bench/huge_page_new.cpp), glibc malloc alone and with
#              its hugetlb tunable, mimalloc's defaults and jemalloc's, and each of those two with its
#              huge-page option from the environment; RUNS rounds, the
#              configurations interleaved within each round, medians of wall and CPU (user + sys) time.
# usage: bench/bench_libraries.sh   (env: RUNS=5, MINUTES=10, BENCH_DIR=tmp dir, BUILD=build, CORE=0,
#                                    SKIP_KERNELS=1 for the allocators only)
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
RUNS="${RUNS:-5}"; MINUTES="${MINUTES:-10}"; BUILD="${BUILD:-$repo/build}"; CORE="${CORE:-0}"
die() { echo "bench_libraries: $*" >&2; exit 1; }
[[ -x /usr/bin/time ]] || die "/usr/bin/time is missing (Debian package time)"
dir="${BENCH_DIR:-$(mktemp -d)}"; mkdir -p "$dir"
[ -n "${BENCH_DIR:-}" ] || trap 'rm -rf "$dir"' EXIT

if [[ "${SKIP_KERNELS:-0}" == 1 ]]; then
  echo "FFT and SHA-256: skipped (SKIP_KERNELS=1)"
elif [[ -x "$BUILD/bench/promanim_fft_bench" ]]; then
  taskset -c "$CORE" "$BUILD/bench/promanim_fft_bench" --reps 7
else
  echo "FFT: skipped, $BUILD/bench/promanim_fft_bench not built (libfftw3-dev: scripts/setup.sh --bench)"
fi
if [[ "${SKIP_KERNELS:-0}" != 1 ]]; then
  [[ -x "$BUILD/bench/promanim_sha256_bench" ]] || die "$BUILD/bench/promanim_sha256_bench not built (cmake --build build)"
  taskset -c "$CORE" "$BUILD/bench/promanim_sha256_bench" --reps 7
fi

BENCH_DIR="$dir" MINUTES="$MINUTES" "$repo/bench/bench_ratios.sh" --generate-only >/dev/null
in="$dir/espeak_${MINUTES}min_16k.wav"
mimalloc_lib=$(ldd "$BUILD/bench/promanim_with_mimalloc" 2>/dev/null | awk '/libmimalloc/ { print $3 }')
configs=(  # label | executable | environment
  "promanim (mimalloc, large pages)|$BUILD/src/promanim|"
  "huge-page new|$BUILD/bench/promanim_with_huge_page_new|"
  "glibc malloc|$BUILD/bench/promanim_with_malloc|"
  "glibc hugetlb=1|$BUILD/bench/promanim_with_malloc|GLIBC_TUNABLES=glibc.malloc.hugetlb=1"
  "mimalloc|$BUILD/bench/promanim_with_mimalloc|"
  "mimalloc large pages|$BUILD/bench/promanim_with_mimalloc|MIMALLOC_LARGE_OS_PAGES=1"
  "jemalloc|$BUILD/bench/promanim_with_jemalloc|"
  "jemalloc thp:always|$BUILD/bench/promanim_with_jemalloc|MALLOC_CONF=thp:always,metadata_thp:auto"
)
[[ -n "$mimalloc_lib" ]] || echo "(promanim_with_mimalloc not built or not linked to libmimalloc)"
median() { sort -g | awk '{ v[NR] = $1 } END { if (NR % 2) print v[(NR + 1) / 2]; else print (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }
# run LABEL_INDEX KIND EXE ENV -> appends "wall cpu" to $dir/alloc_<index>_<kind>.txt
run() {
  local i=$1 kind=$2 exe=$3 envs=$4 args
  if [[ $kind == animate ]]; then args=("$in" --rig "$repo/rigs/pim.glb" --profile "$repo/profiles/pim.json" -o "$dir/out_$i.glb" --quiet)
  else args=(analyze "$in" -o "$dir/tags_$i.json" --quiet); fi
  env $envs /usr/bin/time -f '%e %U %S' -o "$dir/time.txt" taskset -c "$CORE" "$exe" "${args[@]}" >/dev/null
  awk '{ print $1, $2 + $3 }' "$dir/time.txt" >> "$dir/alloc_${i}_$kind.txt"
}
rm -f "$dir"/alloc_*.txt
echo "allocators: $in ($(soxi -D "$in") s), $RUNS rounds, configurations interleaved, core $CORE"
for ((r = 1; r <= RUNS; r++)); do
  for i in "${!configs[@]}"; do
    IFS='|' read -r label exe envs <<<"${configs[$i]}"
    [[ -x "$exe" ]] || continue
    run "$i" animate "$exe" "$envs"
    run "$i" analyze "$exe" "$envs"
  done
done
printf '  %-34s %22s %22s\n' "" "animate wall / cpu s" "analyze wall / cpu s"
for i in "${!configs[@]}"; do
  IFS='|' read -r label exe envs <<<"${configs[$i]}"
  [[ -f "$dir/alloc_${i}_animate.txt" ]] || { printf '  %-34s not built\n' "$label"; continue; }
  aw=$(awk '{print $1}' "$dir/alloc_${i}_animate.txt" | median); ac=$(awk '{print $2}' "$dir/alloc_${i}_animate.txt" | median)
  nw=$(awk '{print $1}' "$dir/alloc_${i}_analyze.txt" | median); nc=$(awk '{print $2}' "$dir/alloc_${i}_analyze.txt" | median)
  same=""; cmp -s "$dir/out_$i.glb" "$dir/out_0.glb" && cmp -s "$dir/tags_$i.json" "$dir/tags_0.json" || same="  OUTPUT DIFFERS"
  printf '  %-34s %10.3f / %-10.3f %10.3f / %-10.3f%s\n' "$label" "$aw" "$ac" "$nw" "$nc" "$same"
done
