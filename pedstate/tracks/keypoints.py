"""COCO-17 keypoint layout, the one every pose source is mapped to."""

import numpy as np

COCO17 = (
    "nose", "l_eye", "r_eye", "l_ear", "r_ear",
    "l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist",
    "l_hip", "r_hip", "l_knee", "r_knee", "l_ankle", "r_ankle",
)  # fmt: skip
J = {name: i for i, name in enumerate(COCO17)}
NUM_JOINTS = len(COCO17)

# Index permutation that swaps every left joint with its right twin (horizontal flip).
FLIP_PERM = np.array(
    [J[n.replace("l_", "#").replace("r_", "l_").replace("#", "r_")] for n in COCO17]
)
