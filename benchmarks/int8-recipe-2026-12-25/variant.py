"""One int8 variant of an fp32 model folder: the folder copied to OUT and its depth network
quantised by the export's own ``quantize_export`` with the given calibration count and method.

    python variant.py FP32_DIR CALIB_DIR OUT --frames N --method minmax|percentile|entropy
"""

import argparse
import shutil
from dataclasses import replace
from pathlib import Path

from undemon.export.quantize import QuantizeOptions, quantize_export

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("fp32", type=Path)
parser.add_argument("calib", type=Path)
parser.add_argument("out", type=Path)
parser.add_argument("--frames", type=int, default=64)
parser.add_argument("--method", default="minmax")
args = parser.parse_args()
shutil.copytree(args.fp32, args.out)
options = replace(QuantizeOptions(), method=args.method)
quantize_export(args.out, args.calib, count=args.frames, options=options, log=print)
