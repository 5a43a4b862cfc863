#!/usr/bin/env python
"""Tables and figure of docs/validation.md from ``tractive.studies.epa`` (run from the repository root).

    .venv/bin/python scripts/validation_docs.py            # prints the markdown, writes the figure
    .venv/bin/python scripts/validation_docs.py --force    # replace docs/figures/validation/validation.png

Reads only the package's files. Prints the statistics per half of the held-out split and cycle, and one
row per point; writes ``docs/figures/validation/validation.png``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tractive.output.figures.validation import validation_figure_png
from tractive.studies.epa import CHARGER_EFFICIENCY, SPLITS, error_statistics, run_validation

REPO = Path(__file__).resolve().parent.parent


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--force", action="store_true", help="replace the figure")
    args = parser.parse_args(argv)
    out = REPO / "docs" / "figures" / "validation" / "validation.png"
    if out.exists() and not args.force:
        parser.error(f"{out} exists: --force replaces it")
    frame = run_validation()
    stats = error_statistics(frame)
    print("| half | cycle | points | bias | mean \\|error\\| | worst \\|error\\| (at) |")
    print("|---|---|---:|---:|---:|---|")
    for name in SPLITS:
        for cycle in ("udds", "hwfet"):
            st = stats["by_split"][name]["by_cycle"][cycle]
            print(f"| {name} | {cycle.upper()} | {st['n_points']} | {st['mean_error_pct']:+.1f} % | "
                  f"{st['mean_abs_error_pct']:.1f} % | {st['max_abs_error_pct']:.1f} % ({st['max_abs_error_at']}) |")
        st = stats["by_split"][name]["excluding_flagged"]
        print(f"| {name} | both | {st['n_points']} | {st['mean_error_pct']:+.1f} % | {st['mean_abs_error_pct']:.1f} % | "
              f"{st['max_abs_error_pct']:.1f} % ({st['max_abs_error_at']}) |")
    print()
    print("| preset | half | cycle | predicted DC | predicted AC | reference AC (n) | error | with EPA road load and ETW |")
    print("|---|---|---|---:|---:|---:|---:|---:|")
    for r in frame.sort_values(["split", "preset", "cycle"]).itertuples(index=False):
        flag = " (flagged)" if r.flag else ""
        print(f"| `{r.preset}` | {r.split} | {r.cycle.upper()} | {r.predicted_dc_wh_per_km:.1f} | "
              f"{r.predicted_ac_wh_per_km:.1f} | {r.reference_ac_wh_per_km:.1f} ({r.reference_n}) | "
              f"{r.error_pct:+.1f} %{flag} | {r.error_epa_road_load_pct:+.1f} % |")
    validation_figure_png(frame, stats, out, overwrite=args.force, charger_efficiency=CHARGER_EFFICIENCY)
    print(f"\nwrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
