# Where the run started (Hydra changes nothing else: hydra.job.chdir is false).
root_dir: ${hydra:runtime.cwd}
# This run's own directory: config, checkpoints, TensorBoard events, metrics.json.
output_dir: ${hydra:runtime.output_dir}
# Generated data and parsed-annotation caches, shared by runs; PEDSTATE_CACHE overrides.
cache_dir: ${oc.env:PEDSTATE_CACHE,${paths.root_dir}/.cache/pedstate}
