# @package loader
# Train on copies of each track whose apparent build is redrawn (pedstate.sequences.body_shape):
# hip and shoulder keypoints closer or further apart, limbs and torso longer or shorter, one
# factor per track, so that body shape and a pose estimator's keypoint placement carry no
# information about walking or standing.
body_shape:
  _target_: pedstate.sequences.body_shape.BodyShape
  copies: 2
  hip_width: [0.6, 1.6]
  shoulder_width: [0.65, 1.5]
  limb_length: 0.08
  torso_length: 0.08
