"""Sample-skeleton figure (placeholder, filled in below)."""


def plot_samples(path):
    raise NotImplementedError
