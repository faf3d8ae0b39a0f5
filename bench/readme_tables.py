"""The README's benchmark tables in Markdown, from bench/results/*.json (so
the figures in the README are those of the last run, not typed by hand).

    python bench/readme_tables.py planner
    python bench/readme_tables.py spatial
    python bench/readme_tables.py first_plan
    python bench/readme_tables.py sim
    python bench/readme_tables.py compiled
    python bench/readme_tables.py solver
    python bench/readme_tables.py family
    python bench/readme_tables.py side_by_side
    python bench/readme_tables.py side_by_side_clearance
    python bench/readme_tables.py side_by_side_squeeze
    python bench/readme_tables.py vs_ipopt
    python bench/readme_tables.py node_load
    python bench/readme_tables.py replan
"""
import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
FILES = {"first_plan": "planner", "spatial": "planner"}         # tables whose results file is another's


def _f(v, digits=4):
    return "-" if v is None else f"{v:.{digits}f}"


def _pct(v, digits=1):
    return "-" if v is None else f"{100 * v:.{digits}f} %"


def _table(columns: list[str], lines: list[list]) -> str:
    """A Markdown table of column names and rows of cells."""
    out = ["| " + " | ".join(columns) + " |", "| " + " | ".join("---" for _ in columns) + " |"]
    return "\n".join(out + ["| " + " | ".join(str(c) for c in line) + " |" for line in lines])


def _spatial_scenarios() -> set[str]:
    """The scenarios of spatial systems (URDF arms)."""
    from coop_dynamics.loading import load_config
    config = load_config()
    return {n for n, sc in config.scenarios.items() if not config.systems[sc.system].planar}


def planner(rows):
    """The planar presets' minimum-time rows against their collocation reference."""
    spatial_scenarios = _spatial_scenarios()
    columns = ["scenario", "mode", "K, spacing", "T", "T_linear_rule", "T_seed", "T_toppra",
               "T_colloc (N = 60 / 120 / 240)", "reference", "T/T_ref - 1", "plan s", "colloc s", "starts converged",
               "spread"]
    lines = []
    for r in rows:
        if r["criterion"] != "min_time" or r.get("T_collocation") is None or r["scenario"] in spatial_scenarios:
            continue
        name = r["scenario"] + (f" (qdd <= {r['acceleration_limit']:g})" if r.get("acceleration_limit") else "")
        byn = " / ".join(_f(v) for v in r["T_collocation_by_N"].values())
        ref = _f(r["T_collocation"]) + (" extrapolated" if r["collocation_reference"] == "extrapolated"
                                        else f" at {r['collocation_reference']}")
        lines.append([name, r["mode"], f"{r['knots']} {r['knot_spacing']}", _f(r["T"]), _f(r["T_linear_rule"]),
                      _f(r["T_seed"], 2), _f(r["T_toppra"]), byn, ref, _pct(r["vs_collocation"]),
                      f"{r['plan_time_s']:.2f}", _f(r["collocation_time_s"], 2), r["collocation_converged_starts"],
                      f"{100 * r['seeds_spread']:.2f} %"])
    return _table(columns, lines)


def spatial(rows):
    """The spatial presets' rows against toppra and their collocation reference."""
    spatial_scenarios = _spatial_scenarios()
    columns = ["scenario", "criterion", "K", "T", "T_toppra", "T_colloc (N = 30 / 60)", "T/T_colloc - 1",
               "plan s", "colloc s", "colloc clearance m", "spread"]
    lines = []
    for r in rows:
        if r["scenario"] not in spatial_scenarios:
            continue
        byn = " / ".join(_f(v) for v in r["T_collocation_by_N"].values()) if r["criterion"] == "min_time" else "-"
        lines.append([r["scenario"], r["criterion"], r["knots"], _f(r["T"]), _f(r["T_toppra"]), byn,
                      _pct(r.get("vs_collocation")), f"{r['plan_time_s']:.2f}",
                      _f(r["collocation_time_s"], 2), _f(r.get("collocation_min_clearance"), 3),
                      f"{100 * r['seeds_spread']:.2f} %"])
    return _table(columns, lines)


def first_plan(rows):
    columns = ["scenario", "criterion", "mode", "first plan s (cache on disk)", "of it one-off s",
               "first plan s (empty cache)", "plan s (median of 5)"]
    return _table(columns, [[r["scenario"], r["criterion"], r["mode"], f"{r['first_plan_s']:.2f}",
                             f"{r['one_off_s']:.2f}".replace("-0.00", "0.00"), f"{r['first_plan_empty_cache_s']:.2f}",
                             f"{r['plan_time_s']:.2f}"] for r in rows if "first_plan_s" in r])


def sim(data):
    columns = ["scenario", "mode", "feed-forward", "peak torque/limit", "closed loop: object mm", "joints mrad",
               "saturated steps", "feed-forward only: object mm", "saturated steps", "real-time factor"]
    lines = []
    for r in data["rows"]:
        c, f = r["closed_loop"], r["feed_forward_only"]
        lines.append([r["scenario"], r["mode"], r["feed_forward"], f"{r['peak_torque_ratio']:.3f}",
                      f"{1e3 * c['object_position_m']:.3f}", f"{1e3 * c['joint_rad']:.2f}",
                      f"{c['saturated_steps']}/{c['steps']}", f"{1e3 * f['object_position_m']:.3f}",
                      f"{f['saturated_steps']}/{f['steps']}", f"{c['real_time_factor']:.1f}"])
    return _table(columns, lines)


def compiled(data):
    columns = ["scenario", "mode", "K", "T", "T numeric path", "plan s", "numeric s", "x", "one evaluation ms",
               "numeric ms", "x"]
    return _table(columns, [[r["scenario"], r["mode"], r["knots"], _f(r["T"]), _f(r["T_numeric"]),
                             f"{r['plan_time_s']:.3f}", f"{r['plan_time_numeric_s']:.3f}", f"{r['speedup']:.2f}",
                             f"{1e3 * r['evaluation_s']:.2f}", f"{1e3 * r['evaluation_numeric_s']:.2f}",
                             f"{r['evaluation_speedup']:.1f}"] for r in data["rows"]])


def solver(data):
    columns = ["scenario", "mode", "K", "T", "T (SLSQP)", "iterations", "SLSQP", "plan s", "SLSQP s", "x",
               "QP ms / iteration", "SLSQP ms / iteration"]
    return _table(columns, [[r["scenario"], r["mode"], r["knots"], _f(r["T"]), _f(r["T_slsqp"]), r["iterations"],
                             r["iterations_slsqp"], f"{r['plan_time_s']:.3f}", f"{r['plan_time_slsqp_s']:.3f}",
                             f"{r['speedup']:.2f}", f"{1e3 * r['qp_per_iteration_s']:.2f}",
                             f"{1e3 * r['qp_per_iteration_slsqp_s']:.2f}"] for r in data["rows"]])


def family(rows):
    columns = ["scenario", "mode", "K", "T", "T_family (free squeeze)", "T_family (planner's squeeze)", "T_ref",
               "T/T_ref - 1", "family/T_ref - 1", "T/T_family - 1", "plan s"]
    return _table(columns, [[r["scenario"], r["mode"], f"{r['knots']} {r['knot_spacing']}", _f(r["T"]),
                             _f(r["free"]["T_family"]), _f(r["spline"]["T_family"]), _f(r["T_reference"]),
                             _pct(r["vs_reference"], 2), _pct(r["free"]["family_vs_reference"], 2),
                             _pct(r["spline"]["plan_vs_family"], 2), f"{r['plan_time_s']:.2f}"] for r in rows])


def side_by_side(data):
    columns = ["scenario", "criterion", f"{data['base']} s", f"{data['this']} s", "x", "x CPU", "T", "T change",
               "cost change"]
    return _table(columns, [[r["scenario"], (r.get("criterion") or "default") + (f", {r['mode']}" if r.get("mode") else ""),
                             f"{r['base_s']:.3f}", f"{r['this_s']:.3f}", f"{r['ratio']:.2f}",
                             f"{r['cpu_ratio']:.2f}" if "cpu_ratio" in r else "-", _f(r["T_this"]),
                             f"{r['T_rel']:+.1e}", f"{r['cost_rel']:+.1e}" if "cost_rel" in r else "-"]
                            for r in data["rows"]])


def vs_ipopt(data):
    grids = [g["N"] for g in data["rows"][0]["grids"]]
    columns = ["scenario", "mode", "T", "plan s"] + [c for N in grids for c in
                                                    (f"IPOPT s (N = {N})", f"iterations (N = {N})", f"plan / IPOPT (N = {N})")]
    return _table(columns, [[r["scenario"], r["mode"], _f(r["T"]), f"{r['plan_time_s']:.3f}"]
                            + [v for g in r["grids"] for v in (f"{g['ipopt_s']:.2f}", str(g["iterations"]), f"{g['ratio']:.3f}")]
                            for r in data["rows"]])


def node_load(data):
    nodes = ["planner", "dynamics", "scene", "sim", "recorder"]
    requests = [k for k in data["rows"][0] if k not in ("case", "idle_cpu")]
    columns = ["nodes"] + [f"{n} idle" for n in nodes] + [f"{r} plan (s)" for r in requests]
    return _table(columns, [[r["case"]] + [_pct(r["idle_cpu"][n], 0) if "idle_cpu" in r else "-" for n in nodes]
                            + [f"{r[q]['plan_s']:.2f}" for q in requests] for r in data["rows"]])


def replan(data):
    columns = ["scenario", "goal moved", "requests", "cold plan s", "warm plan s", "warm / cold", "iterations cold / warm",
               "T warm / cold - 1 (worst)"]
    return _table(columns, [[r["scenario"], f"{100 * r['goal_offset_m']:.0f} cm", r["requests"],
                             f"{r['cold_plan_s']:.3f}", f"{r['warm_plan_s']:.3f}", f"{r['time_ratio']:.2f}",
                             f"{r['cold_iterations']:.0f} / {r['warm_iterations']:.0f}",
                             f"{r['T_warm_vs_cold_worst']:+.1e}"] for r in data["rows"]])


def main(argv):
    name = argv[1] if len(argv) > 1 else "planner"
    table = {"planner": planner, "spatial": spatial, "first_plan": first_plan, "sim": sim, "compiled": compiled, "solver": solver,
             "family": family, "side_by_side": side_by_side, "side_by_side_clearance": side_by_side,
             "side_by_side_squeeze": side_by_side,
             "node_load": node_load, "replan": replan, "vs_ipopt": vs_ipopt}[name]
    print(table(json.loads((ROOT / "bench" / "results" / f"{FILES.get(name, name)}.json").read_text())))


if __name__ == "__main__":
    main(sys.argv)
