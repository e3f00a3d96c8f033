# All four pose groups of the paper. Any subset: features.groups=[position,box]
_target_: pedstate.features.FeatureConfig
groups: [position, distance, angle, angle_dynamic]
dynamic: true
conf_threshold: 0.2
