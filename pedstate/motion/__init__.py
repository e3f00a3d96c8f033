"""Real human motion for training: BVH files read through joint maps (``bvh``, ``maps``) and
labelled by stated rules (``labels``)."""
