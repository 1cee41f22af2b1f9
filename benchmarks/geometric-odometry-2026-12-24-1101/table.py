"""The table of eval_methods.sh's and exact_depth.py's JSON files: per drive and mean per set, each method.

    python table.py OUT_DIR/heldout [OUT_DIR/exact]
"""
import json
import sys
from pathlib import Path

import numpy as np

KEYS = (("t_err_pct", "t_err %", "{:7.2f}"), ("ate_snippet_m", "ATE snip m", "{:10.4f}"),
        ("length_ratio", "length x", "{:8.3f}"), ("step_corr", "step r", "{:6.3f}"))


def rows(folder: Path) -> dict:
    out = {}
    for f in sorted(folder.glob("pose_*.json")):
        _, rest = f.stem.split("_", 1)
        set_, seq, method = rest.rsplit("_", 2)
        out[(set_, seq, method)] = json.loads(f.read_text())["sequences"]
        out[(set_, seq, method)] = next(iter(out[(set_, seq, method)].values()))
    return out


def main() -> None:
    data = {}
    for folder in sys.argv[1:]:
        data.update(rows(Path(folder)))
    print(f"{'set':14} {'drive':5} {'method':10} " + " ".join(f"{h:>10}" for _, h, _ in KEYS))
    for key in sorted(data):
        m = data[key]
        print(f"{key[0]:14} {key[1]:5} {key[2]:10} " + " ".join(f"{fmt.format(m[k]):>10}" for k, _, fmt in KEYS))
    print("\nmean per set")
    for set_ in ("heldout", "heldout-wide", "heldout-close"):
        for method in ("network", "auto", "geometric", "exact-depth"):
            ms = [v for k, v in data.items() if k[0] == set_ and k[2] == method]
            if ms:
                print(f"{set_:14} {len(ms)} dr {method:11} " + " ".join(
                    f"{fmt.format(np.mean([m[k] for m in ms])):>10}" for k, _, fmt in KEYS))


if __name__ == "__main__":
    main()
