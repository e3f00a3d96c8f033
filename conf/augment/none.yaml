# @package loader
# Training tracks as the source gives them (and mirrored: loader.flip).
body_shape: null
