#!/usr/bin/env bash
# Fixed-budget recipe study (train/README.md "Recipe study"): trains one variant of the
# training recipe for a fixed budget of optimiser steps (the same pair-samples for every
# variant: batch x steps), from scratch or from a named start, and prints one row:
#   held-out pairs (train --eval-only on --val): all rotations and pairs <= 60 deg apart:
#     median rotation error as infer measures a pair (3-D alignment, both directions), share
#     under 15 deg, rotation scale (estimated / true angle), pointmap error;
#   the same pairs' pose from ground-truth matches with the own-view pointmaps (the bound of
#     the matches route) and, for a model with a matching head, from its matches;
#   a turntable-shaped draw of held-out pairs (--turntable-pairs N, default 192; 0 = none): N
#     pairs with every 30-deg rotation bin equally often (run.val_rotation_bin_weights), as a
#     turntable video's complete graph has them: median / share under 15 deg / scale;
#   tuning sequences (datagen sequence seeds 2001.., not bench/e2e's 1001..): RRE and
#     @30cm&30deg of `host3r infer --relative-pose R` + `host3r eval run` with the variant's
#     model (R = --relative-pose, default procrustes; matches for a matching-head variant).
# Rows are appended to OUT/rows.md (Markdown) and OUT/rows.jsonl; the run folder is
# OUT/NAME/run (resumable: the same command continues a killed variant).
#   bench/recipes/run_recipe.sh --name NAME --config CONFIG --data SHARDS --val SHARDS
#       [--set key=value]... [--init WEIGHTS] [--seed S] [--steps N] [--max-minutes M]
#       [--tuning K] [--frames F] [--relative-pose pnp|procrustes|matches] [--pairs P] [--host3r EXE] [--out DIR]
#       [--weights MODEL] [--tuning-config FILE] [--rotation-gain G] [--turntable-pairs N]
#       [--paired N --baseline MODEL]
# --paired N --baseline MODEL: the decision table (train/README.md, seventh session): the
# variant and MODEL (the shipped model, measured once per config and N, cached in OUT/baseline_pairs/)
# on the same N held-out pairs (run.val_pairs=N; duplicates of the draw count once), compared
# pair by pair with 95 % bootstrap intervals (bench/recipes/paired_pairs.py); appended to
# OUT/paired.md and to the row's JSON ("paired").
# --weights measures MODEL without training (a reference row, "0" steps): the config and --set
# values still pick the network's resolutions for the held-out pairs.
# --tuning K uses tuning seeds 2001..2000+K (default 10; rows before 2026-12-23 used 2).
# --tuning-config is the tuning sequences' datagen config (default configs/demo/sequence.yaml,
# 256x192 in the category textures; configs/demo/sequence_showme.yaml: 1280x720, printed-
# packaging textures, as bench/e2e's SHOWMe-like table); the row names it.
# --rotation-gain G measures held-out pairs and tuning videos with `infer --rotation-gain G` (each
# directed pair's rotation angle times G; run.val_rotation_gain for the pairs; default 1 = off).
# --pairs is the tuning infer's pair selection (default all, the complete graph of the study
# table's rows; infer's own default is auto = similar:10).
# --steps is the budget (default 3000 steps of the config's batch); --max-minutes (default 0 =
# none) is only a safety bound: a variant stopped by it is marked "(time bound)" in its row.
# Read every difference against the baseline's seed-to-seed spread: run the baseline with two
# --seed values first.
set -euo pipefail
cd "$(dirname "$0")/../.."
host3r=build/default/cli/host3r
name=""
config=""
data=""
val=""
init=""
seed=""
steps=3000
max_minutes=0
tuning=10
frames=60
out=recipes_out
relative_pose=procrustes
pairs=all
weights=""
tuning_config=configs/demo/sequence.yaml
turntable_pairs=192
rotation_gain=1
paired=0
baseline=""
sets=()
command_line="$*"
while [ $# -gt 0 ]; do
  case "$1" in
    --name) name=$2; shift 2 ;;
    --config) config=$2; shift 2 ;;
    --data) data=$2; shift 2 ;;
    --val) val=$2; shift 2 ;;
    --set) sets+=(--set "$2"); shift 2 ;;
    --init) init=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --steps) steps=$2; shift 2 ;;
    --max-minutes) max_minutes=$2; shift 2 ;;
    --tuning) tuning=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --host3r) host3r=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --relative-pose) relative_pose=$2; shift 2 ;;
    --pairs) pairs=$2; shift 2 ;;
    --weights) weights=$2; shift 2 ;;
    --tuning-config) tuning_config=$2; shift 2 ;;
    --turntable-pairs) turntable_pairs=$2; shift 2 ;;
    --rotation-gain) rotation_gain=$2; shift 2 ;;
    --paired) paired=$2; shift 2 ;;
    --baseline) baseline=$2; shift 2 ;;
    -h|--help) sed -n '2,41p' "$0"; exit 0 ;;
    *) echo "run_recipe.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
  esac
done
for v in name config data val; do
  [ -n "${!v}" ] || { echo "run_recipe.sh: --$v is required (try --help)" >&2; exit 2; }
done
case "$name" in *[!A-Za-z0-9._-]*) echo "run_recipe.sh: --name '$name': letters, digits, '.', '_', '-' only" >&2; exit 2 ;; esac
[[ "$steps" =~ ^[1-9][0-9]*$ ]] || { echo "run_recipe.sh: --steps must be a positive integer, got '$steps'" >&2; exit 2; }
[[ "$turntable_pairs" =~ ^[0-9]+$ ]] || { echo "run_recipe.sh: --turntable-pairs must be an integer >= 0, got '$turntable_pairs'" >&2; exit 2; }
[[ "$paired" =~ ^[0-9]+$ ]] || { echo "run_recipe.sh: --paired must be an integer >= 0, got '$paired'" >&2; exit 2; }
if [ "$paired" -gt 0 ] && [ -z "$baseline" ]; then
  echo "run_recipe.sh: --paired needs --baseline MODEL (the model to compare with)" >&2; exit 2
fi
[[ "$tuning" =~ ^[0-9]+$ ]] || { echo "run_recipe.sh: --tuning must be an integer >= 0, got '$tuning'" >&2; exit 2; }
for f in "$host3r" "$config" "$data" "$val" "$tuning_config" ${init:+"$init"} ${weights:+"$weights"} ${baseline:+"$baseline"}; do
  [ -e "$f" ] || { echo "run_recipe.sh: '$f' not found" >&2; exit 1; }
done
[ -n "$seed" ] && sets+=(--set "seed=$seed")
[ -n "$init" ] && sets+=(--set "init=$init")

dir="$out/$name"
run="$dir/run"
mkdir -p "$dir"
if [ -n "$weights" ]; then
  echo "== $name: measuring $weights (no training)"
  model="$weights"
  last_step=0
  train_s=0
else
  echo "== $name: train ($steps steps) -> $run"
  resume=()
  [ -f "$run/checkpoints/latest.json" ] && resume=(--resume)
  t0=$(date +%s)
  "$host3r" train --config "$config" "${sets[@]}" --data "$data" --val "$val" --out "$run" \
    --steps "$steps" --max-minutes "$max_minutes" "${resume[@]}" 2>&1 | tee "$dir/train.log" | grep -E "validation|checkpoint|error|stop" || true
  [ "${PIPESTATUS[0]}" -eq 0 ] || { echo "run_recipe.sh: training of '$name' failed (see $dir/train.log)" >&2; exit 1; }
  train_s=$(( $(date +%s) - t0 ))
  model="$run/model.safetensors"
  last_step=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["step"])' "$run/checkpoints/latest.json")
fi

echo "== $name: held-out pairs"
"$host3r" train --eval-only --config "$config" "${sets[@]}" --set run.val_rotation_gain="$rotation_gain" --weights "$model" \
  --val "$val" 2>"$dir/val_all.err" | tail -n 1 > "$dir/val_all.json"
"$host3r" train --eval-only --config "$config" "${sets[@]}" --set run.val_rotation_gain="$rotation_gain" --set 'data.rotation_bin_weights=[]' --set data.max_rotation_deg=60 --set data.rotation_bins=4 \
  --weights "$model" --val "$val" 2>"$dir/val_60.err" | tail -n 1 > "$dir/val_60.json"
rm -f "$dir/val_tt.json"
if [ "$turntable_pairs" -gt 0 ]; then
  "$host3r" train --eval-only --config "$config" "${sets[@]}" --set run.val_rotation_gain="$rotation_gain" --set 'data.rotation_bin_weights=[]' \
    --set data.max_rotation_deg=180 --set data.rotation_bins=6 --set run.val_pairs="$turntable_pairs" \
    --set 'run.val_rotation_bin_weights=[1,1,1,1,1,1]' --weights "$model" --val "$val" 2>"$dir/val_tt.err" | tail -n 1 > "$dir/val_tt.json"
fi

rm -f "$dir/paired.json"
if [ "$paired" -gt 0 ]; then
  # The baseline's pairs, once per (model, config, N, validation folder): keyed by their hashes.
  # (A variant whose --set changes the network's input resolution needs an OUT of its own.)
  key=$( (sha256sum "$baseline" "$config" | cut -c1-16; realpath "$val") | sha256sum | cut -c1-16)
  base_pairs="$out/baseline_pairs/$(basename "$baseline" .safetensors)_${key}_$paired.jsonl"
  mkdir -p "$out/baseline_pairs"
  if [ ! -f "$base_pairs" ]; then
    echo "== baseline $(basename "$baseline"): $paired held-out pairs"
    "$host3r" train --eval-only --config "$config" "${sets[@]}" --set run.val_pairs="$paired" --weights "$baseline" \
      --val "$val" --pairs-out "$base_pairs.tmp" > "$dir/paired_baseline.log" 2>&1 ||
      { echo "run_recipe.sh: the baseline's pairs failed (see $dir/paired_baseline.log)" >&2; exit 1; }
    mv "$base_pairs.tmp" "$base_pairs"
  fi
  echo "== $name: $paired held-out pairs, paired with the baseline"
  "$host3r" train --eval-only --config "$config" "${sets[@]}" --set run.val_rotation_gain="$rotation_gain" \
    --set run.val_pairs="$paired" --weights "$model" --val "$val" --pairs-out "$dir/pairs_$paired.jsonl" > "$dir/paired.log" 2>&1 ||
    { echo "run_recipe.sh: the variant's $paired pairs failed (see $dir/paired.log)" >&2; exit 1; }
  paired_header="| variant | baseline | pairs | all: median deg / % < 15 / scale | <= 60: median deg / % < 15 | diff all median [95 %] | diff all % < 15 | diff <= 60 median | diff <= 60 % < 15 | diff all scale |"
  [ -f "$out/paired.md" ] || printf '%s\n|%s\n' "$paired_header" "$(printf -- '---|%.0s' {1..10})" > "$out/paired.md"
  bench/recipes/paired_pairs.py "$base_pairs" "$dir/pairs_$paired.jsonl" --name "$name" --json-out "$dir/paired.json" |
    sed "s#^| $name | #| $name | $(basename "$baseline") | #" | tee -a "$out/paired.md"
fi

seq_args=()
for ((i = 0; i < tuning; i++)); do
  s=$((2001 + i))
  seqdir="$out/sequences/seq_${s}_f$frames"
  [ "$tuning_config" = configs/demo/sequence.yaml ] || seqdir+="_$(basename "$tuning_config" .yaml)"
  if [ ! -f "$seqdir/poses.json" ]; then
    echo "== tuning sequence $s ($frames frames)"
    "$host3r" datagen sequence --config "$tuning_config" --set seed="$s" --set sequence.frames="$frames" \
      --out "$seqdir" > "$dir/datagen_$s.log" 2>&1
  fi
  echo "== $name: infer seq_$s"
  "$host3r" infer --frames "$seqdir/rgb" --masks "$seqdir/mask" --weights "$model" --num-frames "$frames" \
    --relative-pose "$relative_pose" --pairs "$pairs" --rotation-gain "$rotation_gain" --out "$dir/infer/seq_$s" > "$dir/infer_$s.log" 2>&1
  seq_args+=(--sequence "$seqdir" --name "seq_$s" --est "$dir/infer/seq_$s")
done
if [ "$tuning" -gt 0 ]; then
  "$host3r" eval run "${seq_args[@]}" --method "$name" --out "$dir/eval" > "$dir/eval.log" 2>&1
fi

python3 - "$dir" "$name" "$last_step" "$steps" "$train_s" "$tuning" "$out" "$command_line" "$relative_pose" "$tuning_config" <<'EOF'
import json, os, sys
d, name, last, steps, train_s, tuning, out, cmd, relative_pose, tuning_config = sys.argv[1:]
def val(f):
    with open(os.path.join(d, f)) as fh:
        return json.loads(fh.read())
a, b = val("val_all.json"), val("val_60.json")
keys = ("rotation_procrustes_median_deg", "rotation_procrustes_under_15", "rotation_procrustes_scale",
        "pointmap_error_mm", "rotation_gt_matches_median_deg", "rotation_matches_median_deg",
        "rotation_matches_under_15", "match_precision", "matching_pairs")
row = {"name": name, "steps": int(last), "budget_steps": int(steps), "train_s": int(train_s), "command": cmd,
       "relative_pose": relative_pose,
       "all": {k: a.get(k, 0) for k in keys}, "le60": {k: b.get(k, 0) for k in keys}}
if os.path.exists(os.path.join(d, "paired.json")):
    row["paired"] = val("paired.json")
if os.path.exists(os.path.join(d, "val_tt.json")):
    tt = val("val_tt.json")
    row["turntable"] = {k: tt.get(k, 0) for k in keys}
    row["turntable"]["pairs"] = tt.get("pairs", 0)
if int(tuning) > 0:
    pose = json.load(open(os.path.join(d, "eval", "results.json")))["pose"]
    agg = pose["aggregate"]
    row["tuning"] = {"rre_mean_deg": agg["rre_mean_deg"], "at30_percent": agg["score_at_30deg_30cm_percent"],
                     "detection_percent": agg["detection_rate_percent"], "config": tuning_config,
                     "per_sequence_rre_deg": [s.get("rre_mean_deg") for s in pose["sequences"]]}
with open(os.path.join(out, "rows.jsonl"), "a") as fh:
    fh.write(json.dumps(row) + "\n")
bound = "" if int(last) >= int(steps) or int(last) == 0 else " (time bound)"
cells = [name, f"{last}{bound}", f"{int(train_s) / 60:.0f}"]
for part in ("all", "le60"):
    r = row[part]
    cells += [f"{r['rotation_procrustes_median_deg']:.1f}", f"{100 * r['rotation_procrustes_under_15']:.1f}",
              f"{r['rotation_procrustes_scale']:.2f}", f"{r['pointmap_error_mm']:.1f}"]
r = row["all"]
cells += [f"{r['rotation_gt_matches_median_deg']:.1f}"]
cells += ([f"{r['rotation_matches_median_deg']:.1f} / {100 * r['rotation_matches_under_15']:.1f}",
           f"{100 * r['match_precision']:.1f}"] if r["matching_pairs"] else ["-", "-"])
tt = row.get("turntable")
cells += ([f"{tt['rotation_procrustes_median_deg']:.1f} / {100 * tt['rotation_procrustes_under_15']:.1f} / "
           f"{tt['rotation_procrustes_scale']:.2f}"] if tt else ["-"])
t = row.get("tuning")
cells += ([relative_pose, f"{t['rre_mean_deg']:.1f}", f"{t['at30_percent']:.1f}", f"{t['detection_percent']:.1f}"]
          if t else [relative_pose, "", "", ""])
header = ("| variant | steps | train min | all: median deg | all: % < 15 | all: scale | all: mm | "
          "<=60: median deg | <=60: % < 15 | <=60: scale | <=60: mm | all: GT-match bound deg | "
          "all: matches deg / % < 15 | match precision % | turntable-shaped: median deg / % < 15 / scale | tuning pose | tuning RRE deg (posed frames) | tuning @30 % | "
          "tuning detection % |")
md = os.path.join(out, "rows.md")
# A new table where the file's last one has other columns (rows of an earlier version).
last_header = None
if os.path.exists(md):
    for line in open(md):
        if line.startswith("| variant |"):
            last_header = line.rstrip("\n")
with open(md, "a") as fh:
    if last_header != header:
        fh.write(("\n" if last_header else "") + header + "\n|" + "---|" * (header.count("|") - 1) + "\n")
    fh.write("| " + " | ".join(cells) + " |\n")
print(header)
print("| " + " | ".join(cells) + " |")
EOF
