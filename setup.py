"""What pyproject.toml cannot declare: conf/ and sweeps/ shipped inside the package.

They stay at the top of the repository (Hydra's usual layout) and install as ``pedstate/conf``
and ``pedstate/sweeps`` (``pedstate.locations`` finds either). Package discovery in pyproject
cannot add packages mapped from other directories, so the lists are built here.
"""

from pathlib import Path

from setuptools import find_packages, setup


def data_packages(package: str, directory: str) -> dict[str, str]:
    """The directory and each subdirectory (config groups) as a package of YAML files."""
    dirs = [Path(directory), *sorted(p for p in Path(directory).rglob("*") if p.is_dir() and p.name != "__pycache__")]
    return {".".join([package, *d.relative_to(directory).parts]): d.as_posix() for d in dirs}


MAPPED = {**data_packages("pedstate.conf", "conf"), **data_packages("pedstate.sweeps", "sweeps")}

setup(
    packages=find_packages(include=["pedstate", "pedstate.*"]) + list(MAPPED),
    package_dir=MAPPED,
    package_data={**{p: ["*.yaml"] for p in MAPPED}, "pedstate": ["pretrained/*", "motion/library/*"]},  # the shipped model and motion library
)
