"""The physics study (topgrasp/sim/study.py) over a folder of synthetic scenes: `make
sim-study`, or `python scripts/sim_study.py FOLDER [--set grasp.top_k=2] [-o rows.json]`."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from topgrasp.config import resolve
from topgrasp.sim import study


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("folder", type=Path, help="scenes with <stem>.gt.json sidecars")
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--per-check", type=int, default=2, help="rejects tried per check")
    parser.add_argument("-o", "--output", type=Path, help="the rows and numbers, as JSON")
    args = parser.parse_args(argv)
    rows = study.run(args.folder, resolve(None, args.overrides), args.workers, args.per_check)
    numbers = study.tables(rows)
    if args.output is not None:
        args.output.write_text(json.dumps({"numbers": numbers, "rows": rows}, indent=1) + "\n")
    print(study.markdown(numbers), end="")


if __name__ == "__main__":
    main()
