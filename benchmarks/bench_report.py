"""What the HTML report costs on top of the run, and what laying its figures out once saves.

For each bundled config (1,000 draws), in one process, interleaved round by round:

* ``json``: ``riskroute run --set output.formats=[json]`` (the baseline: the run without a report);
* ``html, savefig``: the run with the HTML report, its figures saved by matplotlib's plain
  ``savefig`` (a draw to lay out, a draw to render, two constrained-layout passes);
* ``html``: the same with :func:`riskroute.outputs.figures.save_raster` (one layout pass, one
  draw), as riskroute does.

Printed: the best of ``--repeats`` rounds of each, the report's cost (html − json) and the ratio
of the two report costs.

    python benchmarks/bench_report.py [--repeats 3] [--configs brooklyn jacksboro_terrain]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

from click.testing import CliRunner

import riskroute.outputs.figures as figures
from riskroute.cli import main as cli

REPO = Path(__file__).resolve().parents[1]


def _plain_savefig(fig, target, dpi, **kwargs) -> None:
    """matplotlib's savefig, the baseline."""
    fig.savefig(target, dpi=dpi, **kwargs)


def _seconds(config: Path, formats: str, out: Path) -> float:
    args = ["run", str(config), "--out", str(out), "--quiet"]
    args += ["--set", f"output.formats=[{formats}]", "--set", "simulation.draws=1000"]
    start = time.perf_counter()
    result = CliRunner().invoke(cli, args)
    elapsed = time.perf_counter() - start
    if result.exit_code not in (0, 1):
        sys.exit(f"{config.name}: {result.output}")
    return elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--configs", nargs="*", default=["brooklyn", "jacksboro_terrain"])
    args = parser.parse_args()
    load = os.getloadavg()
    print(f"[report] 1000 draws, best of {args.repeats}; load {load[0]:.2f} {load[1]:.2f}")
    save = figures.save_raster
    variants = {"json": ("json", save), "html, savefig": ("json, html", _plain_savefig)}
    variants["html"] = ("json, html", save)
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.configs:
            config = REPO / "configs" / f"{name}.yaml"
            best = dict.fromkeys(variants, math.inf)
            _seconds(config, "json, html", Path(tmp) / "warm")  # imports, numba's cache
            for _ in range(args.repeats):
                for variant, (formats, saver) in variants.items():
                    figures.save_raster = saver
                    try:
                        seconds = _seconds(config, formats, Path(tmp) / variant)
                    finally:
                        figures.save_raster = save
                    best[variant] = min(best[variant], seconds)
            before = best["html, savefig"] - best["json"]
            after = best["html"] - best["json"]
            print(
                f"  {name:20s} json {best['json']:.3f} s, html with savefig "
                f"{best['html, savefig']:.3f} s, html {best['html']:.3f} s; report "
                f"{before:.3f} → {after:.3f} s ({after / before:.2f} ×)"
            )


if __name__ == "__main__":
    main()
