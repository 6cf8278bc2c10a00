#!/bin/sh
# ctest driver: for each case, model_crosscheck (C++) writes weights and outputs, the PyTorch
# reference checks them and writes a .pth, then model_crosscheck checks the .pth import.
# Exit 77 (ctest SKIP_RETURN_CODE) when /usr/bin/python3 or torch is missing.
# usage: run_crosscheck.sh TOOL SCRIPT DIR CONFIG W H [key=value ...]
# REFERENCE_DTYPE=float32 runs the PyTorch reference in float32 (default float64).
set -e
tool="$1"; script="$2"; dir="$3"; config="$4"; w="$5"; h="$6"
shift 6
if [ ! -x /usr/bin/python3 ] || ! /usr/bin/python3 -c "import torch" 2>/dev/null; then
  echo "model_crosscheck: SKIP, /usr/bin/python3 with torch not found"
  exit 77
fi
rm -rf "$dir"
"$tool" gen "$dir" "$config" "$w" "$h" "$@"
/usr/bin/python3 "$script" "$dir" "${REFERENCE_DTYPE:-float64}"
"$tool" pth "$dir" "$config" "$@"
