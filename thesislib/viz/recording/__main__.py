"""``python -m thesislib.viz.recording`` (``make recordings``): write the rerun recordings.

One gait ``.rrd`` per terrain, plus the XOR training and pruning views::

    python -m thesislib.viz.recording [--out recordings] [--terrains carpet ice ...] [--seed 0]
"""

from __future__ import annotations

import sys
from pathlib import Path

from ...config import recordings_dir
from .gait import record_gait
from .xor_views import record_xor_views


def main(argv: list[str] | None = None) -> int:
    """``make recordings``: one gait ``.rrd`` per terrain, plus XOR training and pruning."""
    import argparse

    from tqdm.auto import tqdm

    from ...checks import check_folder_path, check_seed
    from ...terrains import TERRAIN_NAMES, check_terrain

    parser = argparse.ArgumentParser(
        prog="python -m thesislib.viz.recording", description="Write rerun recordings (.rrd)."
    )
    parser.add_argument("--out", type=Path, default=None, help="default: $THESIS_RECORDINGS_DIR")
    parser.add_argument("--terrains", nargs="*", default=list(TERRAIN_NAMES))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-network", action="store_true", help="gait sessions only")
    args = parser.parse_args(argv)
    try:  # every argument before any work
        args.out = recordings_dir() if args.out is None else args.out
        for terrain in args.terrains:
            check_terrain(terrain)
        check_seed(args.seed, "--seed")
        check_folder_path(args.out, "--out")
        for terrain in tqdm(args.terrains, desc="gait recordings"):
            record_gait(terrain, args.out / f"gait_{terrain}.rrd", seed=args.seed)
        if not args.no_network:
            paths = record_xor_views(args.out, seed=args.seed)
            for p in paths:
                print(p)
    except (ValueError, TypeError, OSError) as err:
        parser.exit(2, f"error: {err}\n")
    print(f"recordings in {args.out}: open one with `rerun {args.out}/gait_concrete.rrd`")
    return 0


if __name__ == "__main__":
    sys.exit(main())
