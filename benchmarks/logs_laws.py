"""Which contact law predicts held-out BorealTC runs best (docs/logs.md, "What was tried").

Leave-one-run-out cross-validation (:func:`skidsteer.logs.fit.crossval`) of every terrain
folder given, once per variant:

* ``anisotropic``: the default (``skidsteer.logs.fit.LAWS``);
* ``shear K=…``: the shear-displacement law with the shear modulus fixed at each ``--k``
  value (µy/µx, µx and f_r fitted as usual);
* ``choose``: in every fold, the law with the smallest training yaw-rate error among the
  anisotropic law and the shear-displacement law at each ``--choose-k`` value.

Prints one Markdown table: per terrain and variant, the pooled held-out yaw-rate RMSE
(rad/s) and its ratio to the constant-χ baseline's. About 10 minutes on two cores with the
compiled backend::

    PYTHONPATH=src python benchmarks/logs_laws.py /path/to/borealtc/{ASPHALT,FLOORING,ICE,SANDY_LOAM,SNOW}
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import skidsteer as ss
from skidsteer.logs import read_borealtc
from skidsteer.logs.fit import crossval

PRESET = Path(ss.__file__).parent / "data" / "husky_a200.toml"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dirs", nargs="+")
    ap.add_argument("--k", default="0.005,0.02,0.08", help="fixed shear moduli, m")
    ap.add_argument("--choose-k", default="0.005,0.015,0.04",
                    help="shear moduli offered to the per-fold choice, m")
    ap.add_argument("--json")
    args = ap.parse_args(argv)
    variants = {"anisotropic": (("anisotropic", None),)}
    for k in map(float, args.k.split(",")):
        variants[f"shear K={k:g}"] = (("shear-displacement", k),)
    variants["choose"] = (("anisotropic", None),) + tuple(
        ("shear-displacement", float(k)) for k in args.choose_k.split(","))
    vehicle = ss.load(PRESET)
    rows = {}
    for d in args.dirs:
        logs = [read_borealtc(f) for f in sorted(Path(d).glob("pro_*.csv"))]
        terrain = logs[0].terrain
        for name, laws in variants.items():
            # without the dig-in: the study of docs/logs.md was made before it
            p = crossval(vehicle, logs, laws=laws, digs=(0.0,)).pooled()
            rows.setdefault(terrain, {})[name] = p
            print(f"{terrain} {name}: model {p['model']:.4f}, constant χ "
                  f"{p['constant_icr']:.4f} (ratio {p['ratio_to_constant_icr']:.3f})",
                  flush=True)
    names = list(variants)
    print("\n| terrain | " + " | ".join(names) + " |")
    print("|---|" + "---|" * len(names))
    for terrain, r in rows.items():
        print(f"| {terrain} | " + " | ".join(
            f"{r[n]['model']:.4f} ({r[n]['ratio_to_constant_icr']:.2f})" for n in names) + " |")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
