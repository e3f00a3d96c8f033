"""CLI: python -m pedstate.motion import <BVH file or dir>... [--map auto|cmu|reactidle|<map.json>]
[--output DIR] [--index CSV]   |   python -m pedstate.motion show [DIR]

``import`` converts BVH files (directories are searched recursively) into library form and adds
them to the library at --output (created if absent; a recording of the same name is replaced):
then ``data.motion_library=DIR`` trains with it. ``--map auto`` picks the shipped map whose joints
the file has; another rig needs a JSON joint map (see pedstate/motion/maps.py). ``--index``: a CSV
with a ``file`` column and any of kind, description, repo, commit, path, licence (kept as
metadata). ``show`` prints what a library holds (default: the shipped one).
The shipped library was built by:
    python -m pedstate.motion import ../shared/mocap --index ../shared/mocap/index.csv --output pedstate/motion/library
"""

import argparse
import sys

from pedstate.cli import command
from pedstate.motion.labels import FPS
from pedstate.motion.library import Library, import_bvh


def describe(lib: Library) -> str:
    lines = [f"{lib.directory}: {len(lib)} recordings, digest {lib.digest}"]
    total = {"walking": 0, "standing": 0, "unlabelled": 0}
    for src, s in sorted(lib.summary().items()):
        lines.append(f"  {src}: {s['recordings']} recordings, {s['performers']} performers; " + ", ".join(
            f"{k} {s[k]} frames ({s[k] / FPS:.0f} s)" for k in total))
        for k in total:
            total[k] += s[k]
    lines.append("  all: " + ", ".join(f"{k} {v} frames ({v / FPS:.0f} s)" for k, v in total.items()))
    return "\n".join(lines)


@command("motion", hydra=False)  # a bad file, map or directory: one line, exit code 2
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pedstate.motion", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    imp = sub.add_parser("import", help="convert BVH files into a library")
    imp.add_argument("sources", nargs="+", help="BVH files or directories")
    imp.add_argument("--map", default="auto", help="auto (default), cmu, reactidle or a JSON joint map")
    imp.add_argument("--output", default="motion_library", help="library directory (default: ./motion_library)")
    imp.add_argument("--index", help="CSV of per-file metadata (a 'file' column)")
    show = sub.add_parser("show", help="what a library holds")
    show.add_argument("directory", nargs="?", default=None, help="default: the shipped library")
    a = ap.parse_args(argv)
    lib = import_bvh(a.sources, a.output, a.map, a.index) if a.command == "import" else Library(a.directory)
    print(describe(lib))
    return 0


if __name__ == "__main__":
    sys.exit(main())
