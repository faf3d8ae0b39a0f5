"""Soak (issue 9; `make soak`, not in CI): SOAK_REQUESTS (default 1000)
sequential plans of the default scenario through the service, each waited
for until its closed-chain dynamics arrive. Reports failures, latency
p50 / p95 / p99 (first and last tenth, to see drift) and each node's resident
memory after warm-up and at the end. Writes bench/results/soak.json."""
import os
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_pipeline import quantile, run  # noqa: E402
from benchio import write_results  # noqa: E402

N = int(os.environ.get("SOAK_REQUESTS", "1000"))


def main():
    lat, failures, rss0, rss1 = run(["demo"], N, progress_every=100)
    xs = lat["demo"]
    tenth = max(1, len(xs) // 10)
    row = {"requests": N, "succeeded": len(xs), "failures": len(failures),
           "latency_p50_s": quantile(xs, 0.5), "latency_p95_s": quantile(xs, 0.95), "latency_p99_s": quantile(xs, 0.99),
           "first_tenth_p50_s": quantile(xs[:tenth], 0.5), "last_tenth_p50_s": quantile(xs[-tenth:], 0.5),
           **{f"{n}_rss_mb_start": rss0[n] for n in rss0}, **{f"{n}_rss_mb_end": rss1[n] for n in rss1}}
    for k, v in row.items():
        print(f"{k:<24}{v:.3f}" if isinstance(v, float) else f"{k:<24}{v}")
    write_results("soak", row)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
