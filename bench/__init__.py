"""Benchmark library of ``undemon-bench`` (the runtime's dependencies, OpenVINO when installed;
torch and onnx only for the ``torch-eager`` rows and ``--random-init``, imported lazily).

    from undemon.bench import BenchConfig, run_bench
    result = run_bench(BenchConfig(model=Path("export/"), runs=20))
    print("\\n".join(result.lines))
"""

from undemon.bench.flops import LayerFlops, count_flops_file
from undemon.bench.stats import BlockTiming, LatencyStats, summarize, time_blocks
from undemon.bench.suite import REQUIRED_KEYS, BenchConfig, BenchResult, run_bench
from undemon.bench.targets import Target, evaluate_targets

__all__ = ["BenchConfig", "BenchResult", "run_bench", "REQUIRED_KEYS", "LayerFlops", "count_flops_file", "LatencyStats",
           "summarize", "time_blocks", "BlockTiming", "Target", "evaluate_targets"]
