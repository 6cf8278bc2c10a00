#!/usr/bin/env bash
# End-to-end benchmark on held-out synthetic sequences (seeds >= 1000: objects and grasps the
# training data, seeds 1 and 2, does not contain). Rows:
#   host3r          the shipped model (host3r infer --weights), then host3r recon
#   host3r-focal    the shipped model with the camera's focal known (host3r infer --focal fx)
#   host3r-gt-pm    the same pipeline on pointmaps from GT depth (upper bound of the geometry)
#   host3r-refined  with --refine MODE: the host3r row's poses refined before the reconstruction
#                   (depth: host3r recon --refine-poses depth on the network's depth; neural: host3r
#                   recon --method neural, which refines the poses photometrically), evaluated with
#                   the refined poses (recon/poses.json)
#   colmap          Debian's COLMAP 3.8 on the CPU (host3r eval colmap), poses only; with
#                   --colmap-expert every setting an expert would try (host3r eval colmap
#                   --expert), the reconstruction that registers most frames kept
# Every row is evaluated by `host3r eval run` (SHOWMe protocol) into tables shaped like the
# paper's Tab. 1 (poses) and Tab. 2 (reconstruction); wall time and peak memory per stage
# (GNU time) go to OUT/stages.tsv; OUT/RESULTS.md collects everything.
#   bench/e2e/run_e2e.sh [--host3r EXE] [--sequences K] [--frames N] [--weights FILE]
#                        [--method tsdf|vh|neural] [--out DIR] [--no-colmap] [--seed0 S]
#                        [--pairs P]   (host3r infer --pairs of the network rows; default: infer's)
#                        [--config FILE] (sequence config: configs/demo/sequence.yaml, 256x192;
#                                     configs/demo/sequence_showme.yaml: 1280x720, product textures)
#                        [--colmap-expert] [--colmap-budget S] (expert attempts; no new one after S s)
#                        [--keep-peer] (COLMAP results already in OUT are kept, not run again)
#                        [--gt-pairs P] (--pairs of the GT-pointmap row; default: infer's, the
#                                     complete graph, 0.3 s a pair at 1280x720: window:5 there)
#                        [--refine depth|neural] (adds the host3r-refined row)
set -euo pipefail
cd "$(dirname "$0")/../.."
host3r=build/default/cli/host3r
k=5
frames=60
weights=assets/models/host3r-tiny.safetensors
method=tsdf
out=bench_e2e_out
colmap=1
seed0=1001
pairs=()
config=configs/demo/sequence.yaml
colmap_args=()
colmap_budget=1200
keep_peer=0
gt_pairs=()
refine=none
command_line="$*"
while [ $# -gt 0 ]; do
  case "$1" in
    --host3r) host3r=$2; shift 2 ;;
    --sequences) k=$2; shift 2 ;;
    --frames) frames=$2; shift 2 ;;
    --weights) weights=$2; shift 2 ;;
    --method) method=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --no-colmap) colmap=0; shift ;;
    --seed0) seed0=$2; shift 2 ;;
    --pairs) pairs=(--pairs "$2"); shift 2 ;;
    --config) config=$2; shift 2 ;;
    --colmap-expert) colmap_args=(--expert); shift ;;
    --colmap-budget) colmap_budget=$2; shift 2 ;;
    --keep-peer) keep_peer=1; shift ;;
    --gt-pairs) gt_pairs=(--pairs "$2"); shift 2 ;;
    --refine) refine=$2; shift 2 ;;
    -h|--help) sed -n '2,26p' "$0"; exit 0 ;;
    *) echo "run_e2e.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
  esac
done
[ ${#colmap_args[@]} -gt 0 ] && colmap_args+=(--budget "$colmap_budget")
case "$refine" in
  none|depth|neural) ;;
  *) echo "run_e2e.sh: --refine must be depth or neural, got '$refine'" >&2; exit 2 ;;
esac
for f in "$host3r" "$weights" "$config"; do
  [ -e "$f" ] || { echo "run_e2e.sh: '$f' not found" >&2; exit 1; }
done
mkdir -p "$out"
stages="$out/stages.tsv"
# The previous run's stage rows stay readable for --keep-peer.
[ -f "$stages" ] && mv "$stages" "$out/stages.prev.tsv"
printf 'sequence\tstage\twall_s\tpeak_rss_mb\n' > "$stages"
# run_stage SEQ STAGE cmd...: runs cmd under GNU time, appends wall time and peak RSS.
run_stage() {
  local seq=$1 stage=$2; shift 2
  local tf; tf=$(mktemp)
  echo "== $seq: $stage"
  local rc=0
  /usr/bin/time -f '%e %M' -o "$tf" "$@" || rc=$?
  # GNU time puts "Command exited with non-zero status N" before the numbers on failure.
  read -r wall rss < <(tail -n 1 "$tf"); rm -f "$tf"
  printf '%s\t%s\t%s\t%d\n' "$seq" "$stage" "$wall" $((rss / 1024)) >> "$stages"
  return "$rc"
}

seqs=()
for ((i = 0; i < k; i++)); do
  seed=$((seed0 + i))
  name=seq_$seed
  seqs+=("$name")
  s="$out/sequences/$name"
  if [ ! -f "$s/poses.json" ]; then
    run_stage "$name" datagen "$host3r" datagen sequence --config "$config" \
      --set seed="$seed" --set sequence.frames="$frames" --out "$s"
  fi
  run_stage "$name" infer "$host3r" infer --frames "$s/rgb" --masks "$s/mask" --weights "$weights" \
    --num-frames "$frames" "${pairs[@]}" --out "$out/host3r/$name/infer"
  # A reconstruction that cannot run (too few posed frames) is a result (no mesh), not an error.
  run_stage "$name" recon "$host3r" recon --input "$out/host3r/$name/infer" --method "$method" \
    --out "$out/host3r/$name/recon" || echo "== $name: recon failed (counted as no mesh)"
  if [ "$refine" = depth ]; then
    run_stage "$name" recon-refined "$host3r" recon --input "$out/host3r/$name/infer" --method "$method" \
      --refine-poses depth --out "$out/host3r-refined/$name/recon" || echo "== $name: refined recon failed (counted as no mesh)"
  elif [ "$refine" = neural ]; then
    run_stage "$name" recon-refined "$host3r" recon --input "$out/host3r/$name/infer" --method neural \
      --out "$out/host3r-refined/$name/recon" || echo "== $name: refined recon failed (counted as no mesh)"
  fi
  fx=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["fx"])' "$s/intrinsics.json")
  run_stage "$name" infer-focal "$host3r" infer --frames "$s/rgb" --masks "$s/mask" --weights "$weights" \
    --num-frames "$frames" --focal "$fx" "${pairs[@]}" --out "$out/host3r-focal/$name/infer"
  run_stage "$name" recon-focal "$host3r" recon --input "$out/host3r-focal/$name/infer" --method "$method" \
    --out "$out/host3r-focal/$name/recon" || echo "== $name: recon failed (counted as no mesh)"
  run_stage "$name" infer-gt-pm "$host3r" infer --frames "$s/rgb" --masks "$s/mask" \
    --pointmaps-from-depth "$s" --num-frames "$frames" "${gt_pairs[@]}" --out "$out/host3r-gt-pm/$name/infer"
  run_stage "$name" recon-gt-pm "$host3r" recon --input "$out/host3r-gt-pm/$name/infer" --method "$method" \
    --out "$out/host3r-gt-pm/$name/recon" || echo "== $name: recon failed (counted as no mesh)"
  if [ "$colmap" = 1 ] && [ "$keep_peer" = 1 ] && [ -f "$out/colmap/$name/colmap_peer.json" ]; then
    echo "== $name: colmap kept from the previous run ($out/colmap/$name)"
    awk -F'\t' -v n="$name" '$1 == n && $2 == "colmap"' "$out/stages.prev.tsv" >> "$stages" 2>/dev/null || true
  elif [ "$colmap" = 1 ]; then
    # COLMAP failing on a sequence is a result (no poses), not a benchmark error.
    rm -rf "$out/colmap/$name"
    run_stage "$name" colmap "$host3r" eval colmap --frames "$s/rgb" --masks "$s/mask" "${colmap_args[@]}" \
      --out "$out/colmap/$name" || echo "== $name: COLMAP failed (counted as no poses)"
  fi
done

# evaluate ROW DIR_OF_EST LABEL [with-mesh]
evaluate() {
  local row=$1 label=$2 mesh=$3
  local args=()
  for name in "${seqs[@]}"; do
    args+=(--sequence "$out/sequences/$name" --name "$name")
    case "$row" in
      colmap)
        if [ -f "$out/colmap/$name/poses.json" ]; then args+=(--est "$out/colmap/$name/poses.json"); else args+=(--est -); fi ;;
      host3r-refined)
        # Refinement that did not run leaves the network's poses.
        if [ -f "$out/$row/$name/recon/poses.json" ]; then args+=(--est "$out/$row/$name/recon/poses.json");
        else args+=(--est "$out/host3r/$name/infer"); fi ;;
      *) args+=(--est "$out/$row/$name/infer") ;;
    esac
    if [ "$mesh" = 1 ] && [ -f "$out/$row/$name/recon/mesh.ply" ]; then
      args+=(--mesh "$out/$row/$name/recon")
    else
      args+=(--mesh -)
    fi
  done
  "$host3r" eval run "${args[@]}" --method "$label" --out "$out/eval/$row"
}
evaluate host3r "host3r (shipped model, $method)" 1
evaluate host3r-focal "host3r (shipped model, known focal, $method)" 1
evaluate host3r-gt-pm "host3r (GT pointmaps, $method)" 1
[ "$refine" = depth ] && evaluate host3r-refined "host3r (shipped model, poses refined from depth, $method)" 1
[ "$refine" = neural ] && evaluate host3r-refined "host3r (shipped model, neural recon with pose refinement)" 1
colmap_label="COLMAP 3.8 (CPU)"
[ ${#colmap_args[@]} -gt 0 ] && colmap_label="COLMAP 3.8 (CPU, expert settings)"
[ "$colmap" = 1 ] && evaluate colmap "$colmap_label" 0
res=$(awk '/resolution:/ { gsub(/[^0-9,]/, ""); sub(",", "x"); print; exit }' "$config")

{
  echo "# End-to-end benchmark: $k held-out synthetic sequences, $frames frames, ${res:-?} ($config)"
  echo
  echo "Command: \`bench/e2e/run_e2e.sh $command_line\` ($(date -u +%Y-%m-%dT%H:%MZ), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg))"
  rows=()
  row_names=(host3r host3r-focal host3r-gt-pm)
  [ "$refine" != none ] && row_names+=(host3r-refined)
  row_names+=(colmap)
  for row in "${row_names[@]}"; do [ -f "$out/eval/$row/report.md" ] && rows+=("$out/eval/$row/report.md"); done
  # table N of report FILE: its header, the paper's reference rows (first report only), this run's row.
  table() {
    local n=$1; shift
    local first=1
    for f in "$@"; do
      awk -v n="$n" -v first="$first" '/^\| Method/ { t++ } t == n && /^\|/ {
          if (/^\| Method/ || /^\|---/ || /reference, quoted/) { if (first) print } else if (/this run/) print }
        t == n && !/^\|/ && NF == 0 && seen { exit } t == n { seen = 1 }' "$f"
      first=0
    done
  }
  echo
  echo "## Poses (shaped like the paper's Tab. 1; the paper's rows are SHOWMe, quoted)"
  echo
  table 1 "${rows[@]}"
  echo
  echo "## Reconstruction (shaped like the paper's Tab. 2; COLMAP gives no mesh on the CPU)"
  echo
  table 2 "${rows[@]}"
  echo
  echo "## Per method and sequence (N frames, M posed or registered; RRE / RTE over the M posed"
  echo "frames; detection and threshold scores over all N frames, unposed frames failing)"
  for f in "${rows[@]}"; do
    echo
    echo "$(basename "$(dirname "$f")"):"
    echo
    awk '/^\| Sequence/ { on = 1 } on && /^\|/ { print; next } on { exit }' "$f"
  done
  if [ "$colmap" = 1 ]; then
    echo
    echo "COLMAP attempts per sequence (colmap_peer.json: setting, registered frames, mean reprojection error px, seconds):"
    echo
    for name in "${seqs[@]}"; do
      j="$out/colmap/$name/colmap_peer.json"
      [ -f "$j" ] || { echo "- $name: no attempt log"; continue; }
      python3 - "$j" "$name" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
parts = []
for a in j.get("attempts", []):
    if a.get("skipped"):
        parts.append("{} not run ({})".format(a.get("attempt", "?"), a["skipped"]))
        continue
    err = a.get("mean_reprojection_error_px")
    parts.append("{} {}/{}{}, {:.0f} s".format(a.get("attempt", "?"), a.get("num_registered", 0), j.get("num_frames", "?"),
                 "" if not err else " ({:.2f} px)".format(err), a.get("seconds", 0)))
print("- {}: kept '{}'; ".format(sys.argv[2], j.get("chosen") or "none") + "; ".join(parts))
PY
    done
  fi
  echo
  echo "Full reports: $out/eval/<row>/report.md and report.html."
  echo
  echo "## Wall time (s) and peak memory (MB) per stage, median over sequences"
  echo
  echo "| stage | wall s | peak MB |"
  echo "|---|---:|---:|"
  for stage in datagen infer recon recon-refined infer-focal recon-focal infer-gt-pm recon-gt-pm colmap; do
    # median of column 3 (wall) and 4 (peak) over the sequences; POSIX awk (no asort).
    w=$(awk -F'\t' -v s="$stage" 'NR > 1 && $2 == s { print $3 }' "$stages" | sort -g |
        awk '{ v[NR] = $1 } END { if (NR) print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2) }')
    m=$(awk -F'\t' -v s="$stage" 'NR > 1 && $2 == s { print $4 }' "$stages" | sort -g |
        awk '{ v[NR] = $1 } END { if (NR) print (NR % 2 ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2) }')
    if [ -n "$w" ]; then printf '| %s | %.1f | %.0f |\n' "$stage" "$w" "$m"; fi
  done
} > "$out/RESULTS.md"
echo "results: $out/RESULTS.md"
