"""Maps of a study's results: for two varied keys a heat map of T (cells
that could not be planned marked with their reason), for one key T against
it, and a markdown summary (counts per outcome, T's range, the rows)."""
from __future__ import annotations

import collections
import json
import math
import pathlib

import numpy as np
import pyarrow.parquet as pq


def _load(folder: pathlib.Path):
    table = pq.read_table(folder / "results.parquet")
    meta = json.loads(table.schema.metadata[b"study"])
    return meta, table.to_pylist()


def _short(code: str) -> str:
    return "".join(w[0] for w in code.split("_")) if code else ""


def heat_map(meta, rows, path: pathlib.Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    kx, ky = meta["keys"][:2]
    xs, ys = sorted({r[kx] for r in rows}), sorted({r[ky] for r in rows})
    fig, ax = plt.subplots(figsize=(7.5, 5.5))
    codes = sorted({r["error"] for r in rows if not r["success"]})
    ok_T = [r["T"] for r in rows if r["success"]]
    # the colour scale up to the 95th percentile: a few slow cells at the workspace's edge would wash out the rest
    vmax = float(np.percentile(ok_T, 95)) if ok_T else None
    extend = "max" if ok_T and max(ok_T) > vmax else "neither"
    if len(xs) * len(ys) == len(rows):                  # a grid
        T = np.full((len(ys), len(xs)), np.nan)
        for r in rows:
            T[ys.index(r[ky]), xs.index(r[kx])] = r["T"]
        dx = (xs[1] - xs[0]) if len(xs) > 1 else 1.0
        dy = (ys[1] - ys[0]) if len(ys) > 1 else 1.0
        mesh = ax.pcolormesh(np.array(xs), np.array(ys), np.ma.masked_invalid(T), shading="nearest", cmap="viridis",
                             vmax=vmax)
        for r in rows:
            if not r["success"]:
                ax.add_patch(plt.Rectangle((r[kx] - dx / 2, r[ky] - dy / 2), dx, dy, color="0.85"))
                ax.text(r[kx], r[ky], _short(r["error"]), ha="center", va="center", fontsize=7, color="0.3")
    else:                                               # random samples
        ok = [r for r in rows if r["success"]]
        mesh = ax.scatter([r[kx] for r in ok], [r[ky] for r in ok], c=[r["T"] for r in ok], cmap="viridis", s=25,
                          vmax=vmax)
        for code in codes:
            bad = [r for r in rows if r["error"] == code]
            ax.scatter([r[kx] for r in bad], [r[ky] for r in bad], marker="x", s=25, label=code)
    fig.colorbar(mesh, ax=ax, extend=extend,
                 label="T (s)" + (f" (above {vmax:.2f} s: up to {max(ok_T):.2f} s)" if extend == "max" else ""))
    ax.set_xlabel(kx)
    ax.set_ylabel(ky)
    legend = ", ".join(f"{_short(c)} = {c}" for c in codes)
    ax.set_title(f"{meta['name']}: minimum transfer time" + (f"\n(grey: {legend})" if legend else ""), fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def line(meta, rows, path: pathlib.Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    k = meta["keys"][0]
    ok = sorted((r for r in rows if r["success"]), key=lambda r: r[k])
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot([r[k] for r in ok], [r["T"] for r in ok], "o-")
    for r in rows:
        if not r["success"]:
            ax.axvline(r[k], color="0.8", lw=0.8)
            ax.annotate(r["error"], (r[k], ax.get_ylim()[1]), rotation=90, fontsize=7, va="top")
    ax.set_xlabel(k)
    ax.set_ylabel("T (s)")
    ax.set_title(meta["name"], fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def summary(meta, rows) -> str:
    outcomes = collections.Counter("planned" if r["success"] else r["error"] for r in rows)
    T = [r["T"] for r in rows if r["success"]]
    lines = [f"# Study {meta['name']}", "", f"{len(rows)} of {meta['variants']} variants; base {meta['base']}", "",
             "| outcome | variants |", "| --- | --- |"] + [f"| {k} | {v} |" for k, v in sorted(outcomes.items())]
    if T:
        lines += ["", f"T: min {min(T):.4f} s, median {float(np.median(T)):.4f} s, max {max(T):.4f} s"]
    keys = meta["keys"]
    lines += ["", "| id | " + " | ".join(keys) + " | T (s) | binding | peak torque/limit | clearance (mm) | outcome |",
              "| --- | " + " | ".join("---" for _ in keys) + " | --- | --- | --- | --- | --- |"]
    for r in rows:
        vals = " | ".join("-" if math.isnan(r[k]) else f"{r[k]:.4g}" for k in keys)
        T_ = "-" if math.isnan(r["T"]) else f"{r['T']:.4f}"
        pk = "-" if math.isnan(r["peak_torque_ratio"]) else f"{r['peak_torque_ratio']:.3f}"
        cl = r.get("min_clearance", math.nan)
        cl = "-" if not math.isfinite(cl) else f"{1e3 * cl:.1f} ({r['closest_pair']})"
        lines.append(f"| {r['id']} | {vals} | {T_} | {r['binding'] or '-'} | {pk} | {cl} | "
                     f"{'planned' if r['success'] else r['error']} |")
    return "\n".join(lines) + "\n"


def plot(folder) -> list[pathlib.Path]:
    """Write the maps and summary.md of a study's output folder; their paths."""
    folder = pathlib.Path(folder)
    meta, rows = _load(folder)
    out = []
    if len(meta["keys"]) >= 2:
        heat_map(meta, rows, folder / "map.png")
        out.append(folder / "map.png")
    elif len(meta["keys"]) == 1:
        line(meta, rows, folder / "T.png")
        out.append(folder / "T.png")
    (folder / "summary.md").write_text(summary(meta, rows))
    return out + [folder / "summary.md"]
