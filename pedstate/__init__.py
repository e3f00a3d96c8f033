"""pedstate: walking / standing estimation from 2D pose sequences."""

__version__ = "0.1.0"

# The configs use resolvers (${sweeps_dir:}, ${pid:}): registered on any import of the package,
# so Hydra's compose API works too, not only the entry points.
from pedstate import config as _config  # noqa: E402, F401
