#!/usr/bin/env python3
"""Leave-one-category-out cross-validation over the output of `sparse_tuner --grid`.

  sparse_tuner --cache DIR --grid "..." > grid.txt
  bench/sparse_loco.py grid.txt [--defaults "separation=0.2 lambda=0.3 mu=0.1 outliers=0 residual=1"]

Reads the "R <config> <manifest> ... g10 <pct> ..." rows (fraction of sparse matches within 0.10,
with the symmetry group) and the "# config <i>: <label>" lines. In-sample: the configuration with
the best mean over all manifests. Out-of-sample, per manifest: its figure at the configuration
with the best mean over the other manifests. --defaults adds that configuration's figures.
Ties go to the lower configuration index (the grid's order).
"""
import argparse
import re
import sys


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("grid")
    ap.add_argument("--defaults", default="")
    a = ap.parse_args()
    labels, g10 = {}, {}
    for line in open(a.grid):
        m = re.match(r"# config (\d+): (.*)$", line)
        if m:
            labels[int(m.group(1))] = m.group(2).strip()
            continue
        m = re.match(r"R (\d+) (\S+) .* g10 +([\d.]+)", line)
        if m:
            g10.setdefault(int(m.group(1)), {})[m.group(2)] = float(m.group(3)) / 100
    names = []  # in the order of the grid's output
    for v in g10.values():
        names += [n for n in v if n not in names]
    configs = [c for c in sorted(g10) if all(n in g10[c] for n in names)]
    if not configs:
        sys.exit("no complete configuration in " + a.grid)

    def best(over):
        # Means rounded so that summation order cannot break a tie.
        return max(configs, key=lambda c: (round(sum(g10[c][n] for n in over) / len(over), 9), -c))

    ins = best(names)
    print(f"{len(configs)} configurations, {len(names)} manifests")
    print(f"in-sample choice: config {ins}: {labels.get(ins, '?')}")
    defaults = None
    if a.defaults:
        want = set(a.defaults.split())
        defaults = next((c for c in configs if set(labels.get(c, "").split()) == want), None)
        if defaults is None:
            sys.exit(f"--defaults '{a.defaults}' is not in the grid")
        print(f"defaults: config {defaults}: {labels[defaults]}")
    print("| manifest | in-sample | out-of-sample | fold's choice |" +
          (" defaults |" if defaults is not None else ""))
    print("|---|---|---|---|" + ("---|" if defaults is not None else ""))
    sums = [0.0, 0.0, 0.0]
    for n in names:
        fold = best([m for m in names if m != n])
        row = [g10[ins][n], g10[fold][n]]
        sums[0] += row[0]
        sums[1] += row[1]
        extra = ""
        if defaults is not None:
            sums[2] += g10[defaults][n]
            extra = f" {g10[defaults][n]:.3f} |"
        print(f"| {n} | {row[0]:.3f} | {row[1]:.3f} | {fold}: {labels.get(fold, '?')} |{extra}")
    k = len(names)
    print(f"| mean | {sums[0] / k:.3f} | {sums[1] / k:.3f} | |" +
          (f" {sums[2] / k:.3f} |" if defaults is not None else ""))


if __name__ == "__main__":
    main()
