"""What every benchmark script shares: writing its rows to bench/results/."""
import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]


def write_results(name: str, data) -> pathlib.Path:
    """Write ``data`` as bench/results/<name>.json and say so."""
    out = ROOT / "bench" / "results" / f"{name}.json"
    out.write_text(json.dumps(data, indent=2) + "\n")
    print(f"wrote {out.relative_to(ROOT)}")
    return out
