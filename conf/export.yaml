# python -m pedstate.export ckpt_path=<run dir>/checkpoints/last.ckpt [output=model.onnx]
# Writes output (the frame graph: keypoints, boxes and carried state in, p_walking and new state out), output with .json (feature config, net config, group order,
# tensor layout) and with .npz (folded NumPy weights); paths are relative to the current directory.
task_name: export
ckpt_path: null  # null: the shipped model's checkpoint (pedstate.pretrained)
output: model.onnx
opset: 17
# Largest difference to the torch step tolerated by the self-check after export.
tolerance: 1.0e-5

# Hydra's log and composed config go to a run dir; the files above go where output says.
hydra:
  run:
    dir: outputs/${task_name}/runs/${now:%Y-%m-%d_%H-%M-%S}_${pid:}
  job:
    name: ${task_name}  # the log's name: <task>.log
    chdir: false
