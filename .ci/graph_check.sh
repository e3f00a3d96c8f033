#!/usr/bin/env bash
# The frame graph with nothing of pedstate: a fresh virtual environment with onnxruntime and numpy
# only runs examples/run_graph.py on two realdev clips and must give predict's p_walking to 1e-5.
# Needs ../shared (the realdev clips); without it, says so and passes. Run from the repository root
# with the project's environment active (.ci/run calls it), for predict.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
clips=("$repo/../shared/realdev/clips/cmu_06_01_c00_side_r.json" "$repo/../shared/realdev/clips/cmu_06_01_c02_front.json")
for c in "${clips[@]}"; do
  if [ ! -f "$c" ]; then echo "[graph_check] skipped: $c not found (no ../shared here)"; exit 0; fi
done
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
mkdir "$work/clips" && cp "${clips[@]}" "$work/clips/"
# predict with the shipped model, as users run it
python -m pedstate.predict input="$work/clips" output="$work/predict.csv" hydra.run.dir="$work/predict"
# the same versions as the project's environment, so the step is quick (pip's cache) and reproducible
versions="$(python -c 'import numpy, onnxruntime; print(f"numpy=={numpy.__version__} onnxruntime=={onnxruntime.__version__}")')"
python3 -m venv "$work/venv"
py="$work/venv/bin/python"
"$py" -m pip install -q --no-compile $versions
mkdir "$work/empty" && cd "$work/empty"
unset PYTHONPATH
if "$py" -c "import pedstate" 2>/dev/null; then echo "[graph_check] pedstate is importable here: not a clean test"; exit 1; fi
"$py" "$repo/examples/run_graph.py" "$repo/pedstate/pretrained/model.onnx" "$work"/clips/*.json \
  --compare "$work/predict.csv" --tolerance 1e-5
