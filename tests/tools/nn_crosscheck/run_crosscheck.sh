#!/bin/sh
# ctest driver: nn_crosscheck (C++) writes the cases, nn_crosscheck.py checks them with torch.
# Exit 77 (ctest SKIP_RETURN_CODE) when /usr/bin/python3 or torch is missing.
set -e
tool="$1"
script="$2"
dir="$3"
if [ ! -x /usr/bin/python3 ]; then
  echo "nn_crosscheck: SKIP, /usr/bin/python3 not found"
  exit 77
fi
rm -rf "$dir"
"$tool" "$dir"
exec /usr/bin/python3 "$script" "$dir"
