#!/usr/bin/env bash
# The released form: build the wheel, install it into a fresh virtual environment (no source tree
# on the path), and from an empty directory train briefly, export, predict on a generated clip
# (with that export and with the shipped model), report on a two-job sweep, and train with the
# packaged motion library (motion=mixed). Run from the repository root (.ci/run calls it).
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
start=$SECONDS
step() { echo "[wheel_check] $(( SECONDS - start )) s: $*"; }

step "building the wheel"
rm -rf "$repo/build"  # setuptools' staging directory: a stale one would leak removed files into the wheel
python3 -m pip wheel -q --no-deps "$repo" -w "$work/dist"
rm -rf "$repo/build"
wheel="$(ls "$work"/dist/pedstate-*.whl)"

step "installing it into a fresh virtual environment"
python3 -m venv "$work/venv"
py="$work/venv/bin/python"
# --no-compile: no .pyc for all of torch up front (minutes on a busy machine); imports compile what they use.
"$py" -m pip install -q --no-compile torch==2.13.0            # the CPU build, from this machine's disk
"$py" -m pip install -q --no-compile "$wheel[deploy,plots]"

mkdir "$work/empty" && cd "$work/empty"
export XDG_CACHE_HOME="$work/xdg" OMP_NUM_THREADS=1  # the user cache directory: $XDG_CACHE_HOME/pedstate
unset PYTHONPATH PEDSTATE_CACHE NUMBA_CACHE_DIR
"$py" -c 'import pedstate.cli as c; assert "site-packages" in c.CONFIG_PATH, c.CONFIG_PATH; print(c.CONFIG_PATH)'

step "train"
tiny=(data.num_videos=12 trainer.max_epochs=1 trainer.enable_progress_bar=false plots=false)
"$py" -m pedstate.train "${tiny[@]}" hydra.run.dir=run
test -f run/metrics.json

step "export and predict on a generated clip"
"$py" -m pedstate.export ckpt_path=run/checkpoints/last.ckpt output=model/model.onnx
clip="$(ls "$XDG_CACHE_HOME"/pedstate/synthetic/*/poses/alphapose/video_0001.json)"
"$py" -m pedstate.predict ckpt_path=model/model.onnx input="$clip" output=preds.csv
test "$(wc -l < preds.csv)" -gt 1

step "predict with the shipped model (no ckpt_path)"
"$py" -m pedstate.predict input="$clip" output=shipped.csv
test "$(wc -l < shipped.csv)" -eq "$(wc -l < preds.csv)"

step "a two-job sweep and its report"
"$py" -m pedstate.train -m "${tiny[@]}" seed=0,1 hydra.sweep.dir=sweep
"$py" -m pedstate.report sweep
ls sweep/report.md sweep/report.csv >/dev/null

step "train on the packaged motion library"
"$py" -m pedstate.train "${tiny[@]}" motion=mixed test=false hydra.run.dir=run_mixed
test -f run_mixed/metrics.json

test ! -e .cache && ls -d "$XDG_CACHE_HOME"/pedstate/numba/*/ >/dev/null  # caches (kernels too) in the user cache only
step "passed"
