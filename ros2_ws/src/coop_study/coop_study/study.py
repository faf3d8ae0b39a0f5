"""A study file: loading, validation, and its deterministic expansion into variants.

A study (``config/studies/<name>.yaml``, schema ``config/schema/study.schema.yaml``)
names a base scenario and request settings, and either ``vary`` (keys such as
``goal.x`` or ``object.mass`` over values or ranges, combined as a grid or
drawn at random with ``sampling_seed``) or an explicit ``requests`` list.
``expand`` turns it into ``Variant`` objects with stable ids (``v00000``,
... in expansion order: the grid's last key varies fastest), the same on every
machine and every run.
"""
from __future__ import annotations

import dataclasses
import functools
import itertools
import pathlib

import numpy as np

from coop_dynamics.loading import check_schema, default_config_dir, read_yaml

from coop_dynamics.system import ConfigError


@dataclasses.dataclass(frozen=True)
class Study:
    """A loaded study: ``base`` the request settings every variant shares
    (scenario, criterion, mode, max_iterations, max_seconds, seed), ``keys``
    the varied keys in order, and the variants' values."""
    name: str
    description: str
    source: str
    base: dict
    keys: tuple[str, ...]
    variants: tuple["Variant", ...]


@dataclasses.dataclass(frozen=True)
class Variant:
    """One transfer of a study: its id and the values of the varied keys
    (key -> float; keys a variant of an explicit list does not set are absent)."""
    id: str
    values: dict


@functools.lru_cache(maxsize=4)
def _schema(config_dir: pathlib.Path) -> dict:
    import yaml
    with open(config_dir / "schema" / "study.schema.yaml", encoding="utf-8") as f:
        return yaml.safe_load(f)


def _axis(key: str, spec: dict, source: str) -> list[float]:
    if "values" in spec:
        return [float(v) for v in spec["values"]]
    if "steps" not in spec:
        raise ConfigError(f"{source}: study.vary.{key}: a range on a grid needs steps (the number of values, ends included)")
    lo, hi = spec["range"]
    return [float(v) for v in np.linspace(lo, hi, spec["steps"])]


def _random(vary: dict, n: int, seed: int, source: str) -> list[dict]:
    rng = np.random.default_rng(seed)
    cols = {}
    for key, spec in vary.items():
        if "values" in spec:
            cols[key] = [float(v) for v in rng.choice(np.asarray(spec["values"], float), n)]
        else:
            lo, hi = spec["range"]
            cols[key] = [float(v) for v in rng.uniform(lo, hi, n)]
    return [{k: cols[k][i] for k in vary} for i in range(n)]


def expand(doc: dict, source: str) -> tuple[tuple[str, ...], list[dict]]:
    """(varied keys, one dict of values per variant) of a validated study document."""
    st = doc["study"]
    if "requests" in st:
        keys = tuple(dict.fromkeys(k for r in st["requests"] for k in r))
        return keys, [{k: float(v) for k, v in r.items()} for r in st["requests"]]
    vary = st["vary"]
    keys = tuple(vary)
    if st.get("sampling", "grid") == "random":
        if "samples" not in st:
            raise ConfigError(f"{source}: study.samples: random sampling needs the number of samples")
        return keys, _random(vary, st["samples"], st.get("sampling_seed", 0), source)
    if "samples" in st or "sampling_seed" in st:
        raise ConfigError(f"{source}: study.samples: only random sampling takes samples / sampling_seed")
    axes = [_axis(k, vary[k], source) for k in keys]
    return keys, [dict(zip(keys, combo)) for combo in itertools.product(*axes)]


def load_study(path, config_dir: pathlib.Path | None = None) -> Study:
    """Load and validate a study file; ConfigError naming file, key and reason."""
    path = pathlib.Path(path)
    config_dir = pathlib.Path(config_dir) if config_dir else default_config_dir()
    source = str(path)
    doc = read_yaml(path, source)
    check_schema(doc, _schema(config_dir.resolve()), source)
    keys, rows = expand(doc, source)
    st = doc["study"]
    base = {k: st[k] for k in ("scenario", "criterion", "mode", "max_iterations", "max_seconds", "seed") if k in st}
    variants = tuple(Variant(f"v{i:05d}", values) for i, values in enumerate(rows))
    return Study(st["name"], st.get("description", ""), source, base, keys, variants)
