# python -m pedstate.view input=<poses of a clip> [predictions=preds.csv | ckpt_path=...] [labels=<CSV>] [video=<file>]
# Renders a clip and its predictions: output (MP4 or GIF, every frame) and sheet (a PNG contact
# sheet): each track's skeleton coloured by its state (walking orange, standing blue) with its id
# and p_walking, over the video's frames (video=) or a blank canvas, above a timeline of
# p_walking per track (the labels as a strip under each lane, where labels= is given).
task_name: view
input: ???          # as predict reads it: an AlphaPose JSON, a directory of them, an OpenPose directory
clip: null          # where input holds several clips: the one to draw (its name: file stem or directory)
predictions: null   # predict's CSV (clip,track,frame,p_walking,state); null: predict here, as predict does
ckpt_path: null     # with predictions null: a checkpoint or export to predict with; null: the shipped model
labels: null        # a clip,track,frame,action CSV (as evaluate's labels=): drawn under each track's lane
video: null         # the clip's video file (pose frame f is its frame f, 0 the first); null: a blank canvas
output: view.mp4    # .mp4 (H.264, needs the `view` extra) | .gif (Pillow) | .png (one frame: still) | null: none
still: null         # with output=<name>.png: the frame drawn; null: the middle of the clip
sheet: auto         # the contact sheet PNG; auto: <output's stem>_sheet.png (view_sheet.png without output); null: none
sheet_tiles: 6      # frames on the sheet, spread evenly over the clip
width: 960          # pixels across the scene
crop: true          # true: the part of the frame the clip's people use (widened to the frame's aspect); false: all
canvas_height: 1080 # without video: the blank canvas is image_width x canvas_height source pixels
frames: null        # [first, last] pose frames to draw; null: the clip's first to last detection
fps: 30
# As in conf/predict.yaml (where view predicts, and to link tracks as predict did):
format: auto
backend: auto
max_gap: 12
min_similarity: 0.3
min_length: 1
max_age: 30
image_width: 1920
threshold: 0.5
hysteresis: null
strict: false

hydra:
  run:
    dir: outputs/${task_name}/runs/${now:%Y-%m-%d_%H-%M-%S}_${pid:}
  job:
    name: ${task_name}
    chdir: false
