#!/usr/bin/env bash
# Kill loop (ctest train_kill_loop): `host3r train` is killed with SIGKILL at arbitrary instants
# - inside a step, a checkpoint's file writes and renames, the log append, the final export -
# and restarted (with --resume once a checkpoint exists) until the run completes; the final
# weights, optimiser state and model export must equal an uninterrupted run's byte for byte,
# and log.jsonl must hold every step exactly once.
#   train/kill_loop_test.sh HOST3R HOST3R_DATA_DUMP SOURCE_DIR WORK_DIR
set -euo pipefail
host3r=$1 dump=$2 src=$3 work=$4
rm -rf "$work" && mkdir -p "$work"
"$dump" write-shards "$work/data" shard 4 3 48 48 2 2 >/dev/null
steps=40
cat >"$work/train.yaml" <<EOF
model: $src/configs/model/tiny.yaml
seed: 3
data: {resolutions: [[32, 32]], min_covisibility: 0.0, prefetch_batches: 2}
optim: {batch_size: 2, steps: $steps, warmup_steps: 2, lr: 1.0e-3}
run: {log_every: 1, checkpoint_every: 1, keep_last: 2, val_every: 0, threads: 1}
EOF
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
common=(train --config "$work/train.yaml" --data "$work/data")
start=$(date +%s.%N)
"$host3r" "${common[@]}" --out "$work/whole" >"$work/whole.log" 2>&1
whole_s=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.3f", b - a }')

run="$work/killed"
kills=0
restarts=0
RANDOM=7  # the delays are the same sequence on every run of the test
for ((attempt = 0; attempt < 200; attempt++)); do
  if [ -f "$run/model.safetensors" ] && [ -f "$run/checkpoints/latest.json" ] &&
     grep -q "\"step\": *$steps\b" "$run/checkpoints/latest.json"; then
    break
  fi
  args=(--out "$run")
  if [ -f "$run/checkpoints/latest.json" ]; then
    args+=(--resume)
  else
    rm -rf "$run"  # killed before its first checkpoint: nothing to keep
  fi
  # host3r itself in the background (not a shell function: $! must be its pid, or the kill
  # would hit a subshell and leave the trainer running beside the next one).
  "$host3r" "${common[@]}" "${args[@]}" >>"$work/killed.log" 2>&1 &
  pid=$!
  restarts=$((restarts + 1))
  # 0.02 to 0.3 of an uninterrupted run: from inside the start-up to several steps in.
  delay=$(awk -v w="$whole_s" -v r="$RANDOM" 'BEGIN { printf "%.3f", w * (0.02 + 0.28 * (r % 1000) / 1000) }')
  sleep "$delay"
  kill -9 "$pid" 2>/dev/null || true
  status=0
  wait "$pid" 2>/dev/null || status=$?
  if [ "$status" = 137 ]; then
    kills=$((kills + 1))
  elif [ "$status" != 0 ]; then
    echo "FAIL: a restart exited with status $status (see $work/killed.log)"; exit 1
  fi
done
echo "kill loop: $restarts starts, $kills killed by SIGKILL, uninterrupted run ${whole_s}s"
[ "$kills" -ge 5 ] || { echo "FAIL: only $kills kills landed (expected >= 5)"; exit 1; }
final=$(printf 'step_%08d' "$steps")
for f in checkpoints/$final/model.safetensors checkpoints/$final/optimizer.safetensors model.safetensors; do
  cmp "$work/whole/$f" "$run/$f" || { echo "FAIL: $f differs from the uninterrupted run's"; exit 1; }
done
logged=$(grep -o '"step":[0-9]*' "$run/log.jsonl" | cut -d: -f2 | tr '\n' ' ')
expected=$(seq -s ' ' 1 "$steps")
[ "$logged" = "$expected " ] || { echo "FAIL: log.jsonl steps '$logged', expected '$expected'"; exit 1; }
# A kill after the last checkpoint's save leaves the temp files of that write; the restart
# that completes the run removes every one of them.
leftovers=$(find "$run" -name '*.tmp.*' | wc -l)
[ "$leftovers" = 0 ] || { echo "FAIL: temp files left: $(find "$run" -name '*.tmp.*')"; exit 1; }
echo "kill loop: final weights, optimiser state and export byte-identical; log steps once each; no temp files left"
