#!/usr/bin/env bash
# Inference settings on tuning videos: one model, several `host3r infer` option sets, each run on
# the same tuning sequences (datagen sequence seeds, never bench/e2e's 1001..) and scored with
# `host3r eval run`; one row per option set: RRE mean / @30cm&30deg / detection over the videos,
# per-sequence RRE, median infer seconds per video. Rows go to OUT/settings.md and
# OUT/settings.jsonl; a video already inferred with the same options is not run again (a killed
# sweep continues where it stopped).
#   bench/recipes/infer_settings.sh --weights MODEL --out DIR [--seeds FIRST-LAST] [--frames F]
#       [--tuning-config FILE] [--host3r EXE] [--sequences DIR] --variant 'NAME|INFER ARGS' ...
# --seeds: default 2001-2010 (the recipe study's tuning seeds; 2011.. for a confirmation set).
# --frames: frames per video and `infer --num-frames` (default 60, bench/e2e's count).
# --sequences: where the generated sequences are kept (default OUT/sequences; reused).
# A variant's INFER ARGS are added to `infer --frames --masks --weights --num-frames --out`;
# 'default|' runs infer's defaults. Example:
#   bench/recipes/infer_settings.sh --weights assets/models/host3r-tiny.safetensors --out /work/settings \
#     --variant 'default|' --variant 'rot-huber|--rotation-robust huber'
set -euo pipefail
cd "$(dirname "$0")/../.."
host3r=build/default/cli/host3r
weights=""
out=""
seeds=2001-2010
frames=60
tuning_config=configs/demo/sequence.yaml
sequences=""
variants=()
usage() { sed -n '2,16p' "$0" >&2; exit 2; }
while [ $# -gt 0 ]; do
  [ $# -ge 2 ] || usage
  case "$1" in
    --weights) weights=$2 ;;
    --out) out=$2 ;;
    --seeds) seeds=$2 ;;
    --frames) frames=$2 ;;
    --tuning-config) tuning_config=$2 ;;
    --host3r) host3r=$2 ;;
    --sequences) sequences=$2 ;;
    --variant) variants+=("$2") ;;
    *) echo "infer_settings.sh: unknown option $1" >&2; usage ;;
  esac
  shift 2
done
[ -n "$weights" ] && [ -n "$out" ] && [ ${#variants[@]} -gt 0 ] || usage
[ -f "$weights" ] || { echo "infer_settings.sh: --weights $weights: no such file" >&2; exit 2; }
[[ "$seeds" =~ ^([0-9]+)-([0-9]+)$ ]] || { echo "infer_settings.sh: --seeds $seeds: expected FIRST-LAST" >&2; exit 2; }
first=${BASH_REMATCH[1]}
last=${BASH_REMATCH[2]}
[ "$first" -le "$last" ] || { echo "infer_settings.sh: --seeds $seeds: FIRST > LAST" >&2; exit 2; }
[ -n "$sequences" ] || sequences="$out/sequences"
mkdir -p "$out" "$sequences"
tag="$(basename "$tuning_config" .yaml)"

for v in "${variants[@]}"; do
  [[ "$v" == *"|"* ]] || { echo "infer_settings.sh: --variant '$v': expected 'NAME|INFER ARGS'" >&2; exit 2; }
  name=${v%%|*}
  args=${v#*|}
  [[ "$name" =~ ^[A-Za-z0-9._-]+$ ]] || { echo "infer_settings.sh: variant name '$name': letters, digits, . _ - only" >&2; exit 2; }
  dir="$out/$name"
  mkdir -p "$dir"
  # The same name with other options would mix two settings' videos: refuse.
  if [ -f "$dir/args.txt" ] && [ "$(cat "$dir/args.txt")" != "$args|$weights|$frames|$tuning_config" ]; then
    echo "infer_settings.sh: $dir was run with other options ($(cat "$dir/args.txt")); pick another name" >&2
    exit 2
  fi
  printf '%s' "$args|$weights|$frames|$tuning_config" > "$dir/args.txt"
  seq_args=()
  for ((s = first; s <= last; s++)); do
    seqdir="$sequences/seq_${s}_f${frames}_$tag"
    if [ ! -f "$seqdir/poses.json" ]; then
      echo "== tuning sequence $s ($frames frames, $tag)"
      "$host3r" datagen sequence --config "$tuning_config" --set seed="$s" --set sequence.frames="$frames" \
        --out "$seqdir" > "$sequences/datagen_${s}_f${frames}_$tag.log" 2>&1
    fi
    if [ ! -f "$dir/infer/seq_$s/poses.json" ]; then
      echo "== $name: infer seq_$s"
      # shellcheck disable=SC2086  # the variant's options are words
      "$host3r" infer --frames "$seqdir/rgb" --masks "$seqdir/mask" --weights "$weights" --num-frames "$frames" \
        $args --out "$dir/infer/seq_$s.tmp" > "$dir/infer_$s.log" 2>&1
      rm -rf "$dir/infer/seq_$s"
      mv "$dir/infer/seq_$s.tmp" "$dir/infer/seq_$s"
    fi
    seq_args+=(--sequence "$seqdir" --name "seq_$s" --est "$dir/infer/seq_$s")
  done
  "$host3r" eval run "${seq_args[@]}" --method "$name" --out "$dir/eval" > "$dir/eval.log" 2>&1
  /usr/bin/python3 - "$dir" "$name" "$args" "$out" "$seeds" "$frames" "$tag" "$first" "$last" <<'EOF'
import json, os, statistics, sys
d, name, args, out, seeds, frames, tag, first, last = sys.argv[1:]
pose = json.load(open(os.path.join(d, "eval", "results.json")))["pose"]
agg = pose["aggregate"]
secs = []
for s in range(int(first), int(last) + 1):
    info = json.load(open(os.path.join(d, "infer", f"seq_{s}", "infer.json")))
    t = info.get("timings_s", {}).get("total")
    if t is not None:
        secs.append(t)
row = {"name": name, "infer_args": args, "seeds": seeds, "frames": int(frames), "videos": tag,
       "rre_mean_deg": agg["rre_mean_deg"], "at30_percent": agg["score_at_30deg_30cm_percent"],
       "detection_percent": agg["detection_rate_percent"],
       "per_sequence_rre_deg": [q.get("rre_mean_deg") for q in pose["sequences"]],
       "median_infer_s": statistics.median(secs) if secs else None}
with open(os.path.join(out, "settings.jsonl"), "a") as fh:
    fh.write(json.dumps(row) + "\n")
per = " ".join(f"{x:.0f}" if x is not None else "-" for x in row["per_sequence_rre_deg"])
cells = [name, f"`{args}`" if args.strip() else "(defaults)", f"{seeds} x {frames} ({tag})",
         f"{row['rre_mean_deg']:.1f}", f"{row['at30_percent']:.1f}", f"{row['detection_percent']:.1f}", per,
         f"{row['median_infer_s']:.1f}" if secs else "-"]
header = "| setting | infer options | videos | RRE mean deg | @30cm&30deg % | detection % | per sequence RRE deg | infer s (median video) |"
md = os.path.join(out, "settings.md")
new = not os.path.exists(md)
with open(md, "a") as fh:
    if new:
        fh.write(header + "\n|" + "---|" * (header.count("|") - 1) + "\n")
    fh.write("| " + " | ".join(cells) + " |\n")
print("| " + " | ".join(cells) + " |")
EOF
done
