#!/usr/bin/env bash
# The ladder rows of bench/recon/README.md. Needs the recipe study's tuning sequences and the shipped
# model's infer outputs under $RECIPES (default /work/recipes) (bench/recipes/run_recipe.sh --name shipped ...).
set -e
cd "$(dirname "$0")/../.."
R=${RECIPES:-/work/recipes}  # the recipe study folder (--out of run_recipe.sh)
B=build/default/bench/recon/bench_refine
for s in 2001 2002; do
  echo "== seq_$s GT depth"
  nice $B --input $R/sequences/seq_${s}_f30 --degrees 2,5,10,15,20,25,30 --poses-from $R/shipped/infer/seq_$s/poses.json --out $R/ladder_$s.json 2>&1 | grep "^|"
  echo "== seq_$s network depth (shipped host3r-tiny)"
  nice $B --input $R/sequences/seq_${s}_f30 --depth-from $R/shipped/infer/seq_$s --degrees 0,5,15 --out $R/ladder_net_$s.json 2>&1 | grep "^|\|depth from"
done
