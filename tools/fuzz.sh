#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, -DFISH_FUZZ=ON, clang) in build-fuzz and fuzzes each for SECONDS
# (default 30) after replaying every file in tests/fuzz/regressions/<target>/. Exits nonzero when any target
# crashes (crash, leak, UB, timeout or out-of-memory; libFuzzer keeps the input under build-fuzz/fuzz-artifacts/).
#   tools/fuzz.sh [SECONDS [TARGET...]]     TARGET: model project photo scribble (default all)
#   tools/fuzz.sh 3600                      an hour each (see docs/fuzzing.md)
# FISH_FUZZ_BUILD_DIR overrides the build folder. The growing corpus stays in <build>/fuzz-corpus/<target>
# between runs; the seeds are written fresh by fuzz_seeds into <build>/fuzz-seeds/<target>. One process per
# target, one after another: one core.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${FISH_FUZZ_BUILD_DIR:-$root/build-fuzz}"
seconds="${1:-30}"
[[ "$seconds" =~ ^[0-9]+$ ]] && (( seconds > 0 )) || { echo "usage: $0 [SECONDS [TARGET...]]" >&2; exit 64; }
shift || true
targets=("$@")
(( ${#targets[@]} )) || targets=(model project photo scribble)
for t in "${targets[@]}"; do
  case "$t" in model|project|photo|scribble) ;; *) echo "$0: unknown target $t" >&2; exit 64 ;; esac
done

"$root/tools/setup.sh" --fuzz
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_C_COMPILER_LAUNCHER=ccache -DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFISH_FUZZ=ON \
  -DFISH_BUILD_TESTS=OFF "${launcher[@]}" >/dev/null
cmake --build "$build" --target fuzz -j "$(nproc)"

bin="$build/tests/fuzz"
rm -rf "$build/fuzz-seeds"
"$bin/fuzz_seeds" "$build/fuzz-seeds"

# Sanitizer reports go to files next to the crash inputs: fish_seg points stderr at /dev/null while OpenCV decodes
# (src/seg/image_io.cpp, QuietStderr), which would swallow a report from inside a decoder.
sanitizer_opts() { echo "log_path=$build/fuzz-artifacts/$1/sanitizer"; }
common=(-rss_limit_mb=2048 -timeout=10 -print_final_stats=1)

declare -A maxlen=([model]=65536 [project]=65536 [photo]=16384 [scribble]=16384)
declare -A dict=([model]=model.dict [project]=project.dict [photo]=image.dict [scribble]=image.dict)
failed=0
summary=()
for t in "${targets[@]}"; do
  exe="$bin/fuzz_$t"
  log="$build/fuzz-logs/$t.log"
  artifacts="$build/fuzz-artifacts/$t/"
  mkdir -p "$build/fuzz-corpus/$t" "$artifacts" "$(dirname "$log")"
  : >"$log"
  export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=0:$(sanitizer_opts "$t")"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:$(sanitizer_opts "$t")"

  regressions=()
  if [[ -d "$root/tests/fuzz/regressions/$t" ]]; then
    while IFS= read -r -d '' f; do regressions+=("$f"); done \
      < <(find "$root/tests/fuzz/regressions/$t" -type f ! -name '*.md' -print0 | sort -z)
  fi
  regress="ok"
  if (( ${#regressions[@]} )); then
    if ! "$exe" "${common[@]}" "${regressions[@]}" >>"$log" 2>&1; then
      regress="FAILED"
      failed=1
    fi
  fi

  touch "$artifacts/.start"
  status=0
  "$exe" "${common[@]}" -max_total_time="$seconds" -max_len="${maxlen[$t]}" -dict="$root/tests/fuzz/dict/${dict[$t]}" \
    -artifact_prefix="$artifacts" "$build/fuzz-corpus/$t" "$build/fuzz-seeds/$t" >>"$log" 2>&1 || status=$?
  found=$(find "$artifacts" -type f -newer "$artifacts/.start" \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' \
    -o -name 'oom-*' \) -printf '  %p\n')
  crashes=$(grep -c . <<<"$found" || true)
  (( status == 0 && crashes == 0 )) || failed=1

  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || true)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || true)
  cov=$(grep -o 'cov: [0-9]* ft: [0-9]*' "$log" | tail -1 || true)
  line="$t: ${execs:-?} executions, ${rate:-?} exec/s, ${cov:-cov: ? ft: ?}, ${seconds} s, crashes: $crashes"
  line+=", regressions: ${#regressions[@]} $regress"
  (( status == 0 )) || line+=" (libFuzzer exit $status; see $log)"
  summary+=("$line")
  echo "$line"
  if (( crashes )); then
    echo "$found"
    for r in "$artifacts"sanitizer.*; do
      [[ -f "$r" && "$r" -nt "$artifacts/.start" ]] && { grep -m4 -E 'ERROR|SUMMARY|#[0-9]+ ' "$r" | sed 's/^/    /'; } || true
    done
  fi
done

echo "--- fuzz summary ($seconds s per target)"
printf '%s\n' "${summary[@]}"
exit "$failed"
