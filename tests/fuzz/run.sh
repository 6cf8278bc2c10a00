#!/usr/bin/env bash
# Fuzzes every reader target of tests/fuzz for a bounded time: builds the clang preset `fuzz`
# (libFuzzer + ASan + UBSan, the core libraries and the targets only), then runs each target
# on a copy of its checked-in corpus (corpus/<target>) for SECONDS, with a 2 GB RSS / malloc
# limit (a reader that asks for more than that from a small file is a finding). Findings
# (crash-*, leak-*, oom-*, timeout-*) land in OUT/<target>/; add each, once understood and fixed,
# to corpus/<target> so the replay tests (ctest -L fuzz) keep it fixed. Prints one row per
# target: runs, seconds, coverage, findings; exits 1 on any finding.
#   tests/fuzz/run.sh [--seconds S] [--targets "a b ..."] [--out DIR] [--jobs J] [--seed N] [--no-fork]
#                     [--runs FILE]
# --jobs runs J targets at once (default 1); --seed fixes libFuzzer's seed (default 0: random);
# --no-fork stops each target at its first finding instead of going on in fork mode; --runs FILE
# ("target runs" per line) stops each target listed after that many inputs (SECONDS stays the
# cap; address-space randomisation is turned off for it). A fixed seed, no fork and a run budget
# make a run (nearly) repeatable: what scripts/test does in CI (tests/fuzz/ci_runs.txt), so CI
# tries about the same inputs on every machine fast enough to finish them, not as many as a time
# limit allows (a 20 s CI run once reached an input the same command here never did).
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=60
out=build/fuzz/runs
targets=""
jobs=1
seed=0
fork=1
runs_file=""
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds=$2; shift 2 ;;
    --targets) targets=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --jobs) jobs=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --no-fork) fork=0; shift ;;
    --runs) runs_file=$2; shift 2 ;;
    -h|--help) sed -n '2,18p' "$0"; exit 0 ;;
    *) echo "run.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
  esac
done
[[ "$seconds" =~ ^[1-9][0-9]*$ ]] || { echo "run.sh: --seconds must be a positive integer, got '$seconds'" >&2; exit 2; }
[[ "$jobs" =~ ^[1-9][0-9]*$ ]] || { echo "run.sh: --jobs must be a positive integer, got '$jobs'" >&2; exit 2; }
[[ "$seed" =~ ^[0-9]+$ ]] || { echo "run.sh: --seed must be an integer >= 0, got '$seed'" >&2; exit 2; }
if [ -n "$runs_file" ]; then
  [ -f "$runs_file" ] || { echo "run.sh: --runs file '$runs_file' does not exist" >&2; exit 2; }
  bad=$(grep -v '^#' "$runs_file" | grep -v '^[[:space:]]*$' | grep -Ev '^[a-z_0-9]+ [1-9][0-9]*$' || true)
  [ -z "$bad" ] || { echo "run.sh: $runs_file: expected lines 'target runs', got: $bad" >&2; exit 2; }
fi
command -v clang++ >/dev/null || { echo "run.sh: clang++ missing (scripts/setup installs clang from scripts/deps)" >&2; exit 1; }
cmake --preset fuzz >/dev/null
[ -n "$targets" ] || targets=$(sed -n 's/^set(HOST3R_FUZZ_TARGETS \(.*\))$/\1/p' tests/fuzz/CMakeLists.txt)
cmake --build --preset fuzz -j "$(nproc)" --target $(for t in $targets; do echo "fuzz_$t"; done)
export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions=$PWD/tests/fuzz/lsan.supp:print_suppressions=0
# The HDF5 metadata probe's bound (core/io/hdf5.cpp): 1 s instead of 10, or hang inputs eat the time.
export HOST3R_HDF5_PROBE_SECONDS=1
root=$PWD
mode=(-fork=1 -ignore_crashes=1 -ignore_ooms=1 -ignore_timeouts=1)
[ "$fork" = 1 ] || mode=()
# One target: fuzz it, then write its table row and finding count to $dir/row.txt.
fuzz_one() {
  local t=$1 dir rc last runs cov findings budget=() start elapsed
  if [ -n "$runs_file" ]; then
    local n
    n=$(awk -v t="$t" '$1 == t {print $2}' "$runs_file")
    # -reload=0: the corpus is not re-read on a clock, so what is tried does not hang on timing.
    [ -z "$n" ] || budget=(-runs="$n" -reload=0)
  fi
  # Address-space randomisation changes the coverage hash tables see (and so which inputs are
  # kept): a budgeted run turns it off where the kernel allows.
  local launch=()
  if [ ${#budget[@]} -gt 0 ] && setarch -R true 2>/dev/null; then launch=(setarch -R); fi
  dir=$(realpath -m "$out/$t")
  rm -rf "$dir" && mkdir -p "$dir/corpus"
  cp "$root"/tests/fuzz/corpus/"$t"/* "$dir/corpus/"
  set +e
  start=$(date +%s)
  # Fork mode: a finding is saved and fuzzing goes on for the whole time (each job a child).
  (cd "$dir" && "${launch[@]}" "$root/build/fuzz/tests/fuzz/fuzz_$t" corpus "${mode[@]}" -seed="$seed" \
    -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=20 \
    -max_len=65536 -artifact_prefix="$dir/" "${budget[@]}" >log.txt 2>&1)
  rc=$?
  elapsed=$(( $(date +%s) - start ))
  set -e
  last=$(grep -a '^#[0-9]*: cov:' "$dir/log.txt" | tail -1 || true)
  [ -n "$last" ] || last=$(grep -a '^#[0-9]*[[:space:]]' "$dir/log.txt" | tail -1 || true)
  runs=$(echo "$last" | sed -n 's/^#\([0-9]*\).*/\1/p')
  cov=$(echo "$last" | sed -n 's/.* cov: \([0-9]*\).*/\1/p')
  if [ "$fork" = 1 ]; then
    # The fork-mode parent's counters (oom/timeout/crash) are the findings; each one's input is
    # an artifact in $dir.
    findings=$(echo "$last" | sed -n 's|.*oom/timeout/crash: \([0-9]*\)/\([0-9]*\)/\([0-9]*\).*|\1 \2 \3|p' |
               awk '{print $1 + $2 + $3}')
  else
    # Without fork a finding ends the run with a non-zero exit and one artifact.
    findings=$([ "$rc" = 0 ] && echo 0 || echo 1)
  fi
  findings=${findings:-0}
  # Artifacts count too: one written by a forked child of the target (the HDF5 metadata probe's)
  # is in no counter of libFuzzer's (25 oom-* files of the shard target once showed 0 findings).
  local artifacts
  artifacts=$(find "$dir" -maxdepth 1 -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'oom-*' -o -name 'timeout-*' \) | wc -l)
  [ "$artifacts" -le "$findings" ] || findings=$artifacts
  echo "$findings | $t | ${runs:-?} | $elapsed | ${cov:-?} | $(ls "$root"/tests/fuzz/corpus/"$t" | wc -l) / $(ls "$dir/corpus" | wc -l) | $findings |" >"$dir/row.txt"
}
echo "| target | runs | seconds | coverage (edges) | corpus in / out | findings |"
echo "|---|---|---|---|---|---|"
running=0
for t in $targets; do
  if [ "$running" -ge "$jobs" ]; then wait -n || true; running=$((running - 1)); fi
  fuzz_one "$t" &
  running=$((running + 1))
done
wait
found=0
for t in $targets; do
  row=$(cat "$(realpath -m "$out/$t")/row.txt")
  found=$((found + ${row%% *}))
  echo "|${row#* |}"
  if [ "${row%% *}" != 0 ]; then
    # The report's end (sanitizer or libFuzzer summary, the artifact's name) where CI shows it.
    echo "  $t: finding; the end of $(realpath -m "$out/$t")/log.txt:" >&2
    grep -av '^#[0-9]' "$(realpath -m "$out/$t")/log.txt" | tail -n 40 | sed 's/^/    /' >&2
  fi
done
echo
echo "$found finding(s); logs and artifacts in $out"
[ "$found" = 0 ]
