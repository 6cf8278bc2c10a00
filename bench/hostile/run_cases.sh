#!/usr/bin/env bash
# Hostile inputs: runs every reader the CLI reaches on files that nest, declare or claim far
# more than they hold (bench/hostile/make_cases.py writes them), each under a time and memory
# bound, and prints one Markdown row per case: exit code, seconds, max RSS, the message's first
# line, and whether it ended as it must (exit 1, the file named, < 1 GB, < 30 s).
#   bench/hostile/run_cases.sh [--host3r EXE] [--out DIR]
set -uo pipefail
cd "$(dirname "$0")/../.."
host3r=build/default/cli/host3r
out=/tmp/host3r_hostile
while [ $# -gt 0 ]; do
  case "$1" in
    --host3r) host3r=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    -h|--help) sed -n '2,6p' "$0"; exit 0 ;;
    *) echo "run_cases.sh: unknown option '$1' (try --help)" >&2; exit 2 ;;
  esac
done
[ -x "$host3r" ] || { echo "run_cases.sh: '$host3r' is not an executable (build first)" >&2; exit 1; }
command -v /usr/bin/time >/dev/null || { echo "run_cases.sh: /usr/bin/time missing (apt install time)" >&2; exit 1; }
rm -rf "$out" && mkdir -p "$out/files"
/usr/bin/python3 bench/hostile/make_cases.py "$out/files" || exit 1
f="$out/files"
mkdir -p "$f/folder_as_file"
failed=0
echo "| case | command | exit | s | max RSS MB | message | ok |"
echo "|---|---|---|---|---|---|---|"
# case NAME FILE-THAT-MUST-BE-NAMED ARGS...
case_() {
  local name=$1 named=$2
  shift 2
  local log="$out/$name.log"
  /usr/bin/time -f "%e %M" -o "$out/$name.time" timeout 60 prlimit --as=$((8 << 30)) "$host3r" "$@" >"$log" 2>&1
  local rc=$?
  # The last line is "seconds KB" (/usr/bin/time puts "Command exited with ..." before it).
  read -r secs rss_kb < <(tail -1 "$out/$name.time") || { secs=?; rss_kb=0; }
  local msg
  msg=$( (grep -a -m1 'error' "$log" || grep -a -v '^\s*$' "$log" | head -1) | cut -c1-160 | sed 's/|/\\|/g')
  local ok=yes
  [ "$rc" = 1 ] || ok=no
  grep -qF "$(basename "$named")" "$log" || ok=no
  [ "$((rss_kb / 1024))" -lt 1024 ] || ok=no
  awk -v s="$secs" 'BEGIN { exit !(s < 30) }' || ok=no
  [ "$ok" = yes ] || failed=$((failed + 1))
  echo "| $name | \`${*/#$f\//}\` | $rc | $secs | $((rss_kb / 1024)) | $msg | $ok |"
}
case_ deep-shape "$f/deep_shape.safetensors" inspect "$f/deep_shape.safetensors"
case_ deep-offsets "$f/deep_offsets.safetensors" inspect "$f/deep_offsets.safetensors"
case_ deep-json-format "$f/deep_format.json" eval poses --gt "$f/gt_poses.json" --est "$f/deep_format.json" --out "$out/e1"
case_ deep-json-matrix "$f/deep_matrix.json" eval poses --gt "$f/gt_poses.json" --est "$f/deep_matrix.json" --out "$out/e2"
case_ json-1e400 "$f/huge_number.json" eval poses --gt "$f/gt_poses.json" --est "$f/huge_number.json" --out "$out/e3"
case_ folder-as-est "$f/folder_as_file" eval poses --gt "$f/gt_poses.json" --est "$f/folder_as_file" --out "$out/e4"
case_ folder-as-config "$f/folder_as_file" train --config "$f/folder_as_file" --data "$f" --out "$out/t1"
case_ pickle-1M-lists "$f/deep_lists.pth" inspect "$f/deep_lists.pth"
case_ pickle-self-dict "$f/self_dict.pth" inspect "$f/self_dict.pth"
case_ npz-4GB-entry "$f/huge_entry.npz" inspect "$f/huge_entry.npz"
case_ npy-2^62-shape "$f/huge_shape.npy" inspect "$f/huge_shape.npy"
case_ png-30000^2 "$f/huge.png" inspect --stats "$f/huge.png"
case_ exr-32768^2 "$f/huge.exr" inspect "$f/huge.exr"
case_ glb-4GB-chunk "$f/chunk.glb" inspect "$f/chunk.glb"
case_ stl-1e9-triangles "$f/many.stl" inspect "$f/many.stl"
case_ ply-1e12-vertices "$f/many.ply" inspect "$f/many.ply"
case_ open-hand-1e12 "$f/hand_1e12.txt" datagen sample-grasps --count 1 --hand "$f/hand_1e12.txt"
mkdir -p "$f/frames"
/usr/bin/python3 -c 'import sys, zlib, struct
def chunk(k, d): return struct.pack(">I", len(d)) + k + d + struct.pack(">I", zlib.crc32(k + d))
png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 8, 8, 8, 2, 0, 0, 0)) + chunk(b"IDAT", zlib.compress(b"".join(b"\0" + b"\x80" * 24 for _ in range(8)))) + chunk(b"IEND", b"")
[open(f"{sys.argv[1]}/{i:04d}.png", "wb").write(png) for i in range(3)]' "$f/frames"
case_ model-metadata-only "$f/config_only.safetensors" infer --frames "$f/frames" --weights "$f/config_only.safetensors" \
  --out "$out/i1"
if [ -f "$f/overflow.h5" ]; then
  case_ h5-2^68-elements "$f/overflow.h5" inspect --stats "$f/overflow.h5"
  case_ h5-2GB-unallocated "$f/unallocated.h5" inspect --stats "$f/unallocated.h5"
fi
# Inputs the fuzz targets found (tests/fuzz/corpus): assimp's OFF reader, libhdf5's global heap,
# OpenEXR's header attributes, assimp's PLY header loop.
tail -c +2 tests/fuzz/corpus/mesh/off_index_crash >"$f/index.off"
tail -c +2 tests/fuzz/corpus/mesh/ply_magic_case_hang >"$f/case_magic.ply"
cp tests/fuzz/corpus/exr/attribute_size_1_9e9 "$f/big_attribute.exr"
cp tests/fuzz/corpus/hdf5/global_heap_crash_1 "$f/heap_crash.h5"
cp tests/fuzz/corpus/hdf5/global_heap_hang "$f/heap_hang.h5"
case_ off-index-past-vertices "$f/index.off" inspect "$f/index.off"
case_ h5-global-heap-crash "$f/heap_crash.h5" inspect "$f/heap_crash.h5"
case_ h5-global-heap-hang "$f/heap_hang.h5" inspect "$f/heap_hang.h5"
case_ exr-1.9GB-attribute "$f/big_attribute.exr" inspect "$f/big_attribute.exr"
case_ ply-header-loop "$f/case_magic.ply" inspect "$f/case_magic.ply"
echo
echo "$failed case(s) not ended as they must; logs in $out"
[ "$failed" = 0 ]
