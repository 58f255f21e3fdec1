"""``python -m thesislib.viz.recording`` (``make recordings``): write the rerun recordings.

One gait ``.rrd`` per terrain, plus the XOR training and pruning views::

    python -m thesislib.viz.recording [--out recordings] [--terrains carpet ice ...] [--seed 0]
"""

from __future__ import annotations

import sys
from pathlib import Path

from ...config import recordings_dir
from .gait import record_gait
from .training_views import record_xor_views


def main(argv: list[str] | None = None) -> int:
    """``make recordings``: one gait ``.rrd`` per terrain, plus XOR training and pruning."""
    import argparse

    from tqdm.auto import tqdm

    from ...terrains import TERRAIN_NAMES

    parser = argparse.ArgumentParser(
        prog="python -m thesislib.viz.recording", description="Write rerun recordings (.rrd)."
    )
    parser.add_argument("--out", type=Path, default=recordings_dir())
    parser.add_argument("--terrains", nargs="*", default=list(TERRAIN_NAMES))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-network", action="store_true", help="gait sessions only")
    args = parser.parse_args(argv)
    for terrain in tqdm(args.terrains, desc="gait recordings"):
        record_gait(terrain, args.out / f"gait_{terrain}.rrd", seed=args.seed)
    if not args.no_network:
        paths = record_xor_views(args.out, seed=args.seed)
        for p in paths:
            print(p)
    print(f"recordings in {args.out}: open one with `rerun {args.out}/gait_concrete.rrd`")
    return 0


if __name__ == "__main__":
    sys.exit(main())
