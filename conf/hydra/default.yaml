# One directory per run; the pid keeps runs started in the same second apart, and
# multirun jobs each get their own numbered subdirectory. No ':' in any name.
run:
  dir: ${first:${oc.select:resume,null},outputs/${task_name}/runs/${now:%Y-%m-%d_%H-%M-%S}_${pid:}}
sweep:
  dir: outputs/${task_name}/multiruns/${now:%Y-%m-%d_%H-%M-%S}_${pid:}
  subdir: ${hydra.job.num}
job:
  name: ${task_name}  # the log's name: <task>.log
  chdir: false
