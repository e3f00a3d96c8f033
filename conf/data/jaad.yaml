# A JAAD checkout: data=jaad data.root=/path/to/JAAD [data.poses=/path/to/alphapose]
_target_: pedstate.data.JaadSource
root: ???
split: default
subsets:
  train: [train]
  val: [val]
  test: [test]
poses: null
max_occlusion: part
min_height: 0
min_iou: 0.3
strict: true
