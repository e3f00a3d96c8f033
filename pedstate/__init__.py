"""pedstate: walking / standing estimation from 2D pose sequences."""

__version__ = "0.1.0"
