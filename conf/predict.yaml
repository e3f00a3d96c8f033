# python -m pedstate.predict input=<poses> output=preds.csv [ckpt_path=<run>/checkpoints/last.ckpt]
# input: an AlphaPose results JSON, a directory of them (one clip per file), an OpenPose
# --write_json directory (one clip), or a directory of OpenPose directories. Paths are
# relative to the current directory.
defaults:
  - engine: local  # local (this process) | dask (pip install "pedstate[corpus]"): see conf/engine/
  - _self_

task_name: predict
ckpt_path: null  # null: the shipped model (pedstate.pretrained); or a training checkpoint, or an exported model.onnx
input: ???
output: preds.csv
format: auto     # auto | alphapose | coco | openpose
backend: auto    # auto (an export, the shipped model's too: onnx where onnxruntime is installed; a checkpoint: fast if numba is installed, else numpy) | fast | numpy | onnx (the frame graph) | torch: all give the same numbers
# Where the input has no track ids, detections are linked into tracks online, one-to-one per
# frame (pedstate.tracks.linking.link_detections).
max_gap: 12      # frames a linked track may go undetected and still continue
min_similarity: 0.3  # 0.5 x IoU with the track's predicted box + 0.5 x keypoint similarity (OKS)
min_length: 1    # linked tracks with fewer detections are dropped (1 keeps all; more is not online)
max_age: 30      # the estimator drops a track unseen for more frames than this
image_width: 1920  # the camera's image width in pixels (the box and drift groups read position in the image)
threshold: 0.5   # state = walking where p_walking >= threshold
# or a state that does not flicker: walking from p_walking >= enter, standing from p_walking < leave
hysteresis: null # e.g. {enter: 0.7, leave: 0.3} (replaces threshold for the state column)
strict: false    # false: skip malformed detections, counted in the log; true: stop at the first

hydra:
  run:
    dir: outputs/${task_name}/runs/${now:%Y-%m-%d_%H-%M-%S}_${pid:}
  job:
    name: ${task_name}  # the log's name: <task>.log
    chdir: false
