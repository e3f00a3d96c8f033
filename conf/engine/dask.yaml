# The clips spread over Dask workers (pip install "pedstate[corpus]"): one task per clip, the
# rows gathered here and written in the same order as engine=local writes them.
#   python -m pedstate.predict input=<dir> output=preds.csv engine=dask engine.workers=4
#   python -m pedstate.predict input=<dir> output=preds.csv engine=dask engine.address=tcp://<scheduler>:8786
name: dask
address: null          # null: start a local cluster of `workers` processes; or a running scheduler's address
workers: 2             # processes of the local cluster (not used with address)
threads_per_worker: 1  # each thread runs its own estimator; 1 = one core per worker
clips_per_task: 4      # clips sent to a worker at a time: fewer round trips through the scheduler
timeout: 30            # seconds to wait for the scheduler at `address`
