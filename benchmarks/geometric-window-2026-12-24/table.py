"""Set means of a window_probe raw output: per depth (net, exact) and variant, t_err % / snippet ATE m / length x,
and the decision rule's figures (README.txt) for each window setting.

    python table.py window_probe-DATE-HHMM-*.txt > table-DATE-HHMM.txt
"""
import re
import sys
from collections import defaultdict

import numpy as np

LINE = re.compile(r"^(\S+)/(\d+) (net|exact)\s+(.+?)\s+t_err\s+(\S+)%\s+ATE snip (\S+) m\s+length (\S+)")
REAL = re.compile(r"^real-grey net\s+(.+?)\s+t_err\s+(\S+)%\s+ATE snip (\S+) m\s+length (\S+)")
SETS = ("heldout", "heldout-wide", "heldout-close")


def main() -> None:
    rows = defaultdict(list)  # (kind, variant, set) -> [(t, ate, length)]
    real, order = [], []
    for line in (x for path in sys.argv[1:] for x in open(path)):
        m = LINE.match(line)
        if m:
            set_, _, kind, variant, *vals = m.groups()
            rows[(kind, variant, set_)].append(tuple(float(v) for v in vals))
            if variant not in order:
                order.append(variant)
        m = REAL.match(line)
        if m:
            real.append((m.group(1), m.group(2), m.group(3), m.group(4)))
    mean = {key: np.mean(v, axis=0) for key, v in rows.items()}
    for kind in ("net", "exact"):
        print(f"\n{kind} depth: set mean t_err % / snippet ATE m / length x")
        print(f"{'variant':56}" + "".join(f"{s:>26}" for s in SETS))
        for variant in order:
            cells = [mean.get((kind, variant, s)) for s in SETS]
            print(f"{variant:56}" + "".join(f"{'-':>26}" if c is None else f"{c[0]:9.2f} / {c[1]:.4f} / {c[2]:.3f}"
                                            for c in cells))
    print("\nThe rule (README.txt): (a) mean net t_err over heldout, heldout-wide drops >= 10% relative; "
          "(b) net snippet ATE (4 decimals) rises on no set; (c) exact mean t_err over 3 sets does not rise")
    base = {kind: [mean[(kind, "current", s)] for s in SETS] for kind in ("net", "exact")}
    a0, c0 = np.mean([base["net"][0][0], base["net"][1][0]]), np.mean([b[0] for b in base["exact"]])
    for variant in order[1:]:
        net = [mean[("net", variant, s)] for s in SETS]
        exact = [mean[("exact", variant, s)] for s in SETS]
        a = np.mean([net[0][0], net[1][0]])
        b = all(round(n[1], 4) <= round(o[1], 4) for n, o in zip(net, base["net"]))
        c = np.mean([e[0] for e in exact])
        ok = a <= 0.9 * a0 and b and c <= c0
        print(f"{variant:56} (a) {a:.2f} vs {a0:.2f} ({100 * (a / a0 - 1):+.1f}%)  (b) {'yes' if b else 'no'}  "
              f"(c) {c:.2f} vs {c0:.2f}  -> {'WINS' if ok else 'fails'}")
    print("\nreal grey drive (network depth, record only): t_err % / snippet ATE m / length x")
    for variant, t, a, length in real:
        print(f"{variant:56} {t:>6} / {a} / {length}")


if __name__ == "__main__":
    main()
