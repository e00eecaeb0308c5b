"""dtfel: discrete-time feedback error learning from Python.

Exact PR/SPR tests with KYP certificates, gain regions and design, simulation
of every adaptive law, sweeps and robustness studies. The package calls the
dtfel Rust library directly (no subprocess); results equal the command line's
``dtfel`` bit for bit.

Quick start::

    >>> import dtfel
    >>> v = dtfel.spr([1.0, 0.2], [1.0, -0.5])
    >>> v.strictly_positive_real
    True
    >>> run = dtfel.simulate("scenarios/s1.toml")        # doctest: +SKIP
    >>> run.outcome, run.summary["rms_error"]            # doctest: +SKIP

Errors in what you pass raise :class:`ConfigError` (a ``ValueError``) with
the message the command line prints; its ``path`` is the field the message
names, as a tuple (``("plant", "basis", 1)`` for ``plant.basis[1]``, the
second entry: list entries count from 0, as in a study's field), or None.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Mapping, Optional, Sequence, Union

import numpy as np

from . import _dtfel
from ._dtfel import ConfigError

__all__ = [
    "ConfigError",
    "Certificate",
    "SprResult",
    "Run",
    "spr",
    "gains",
    "regions",
    "design",
    "simulate",
    "sweep",
    "study",
]

Scenario = Union[str, "os.PathLike[str]", Mapping[str, Any]]


def _source(scenario: Scenario):
    """(kind, value) for the native layer: a path, TOML text or a dict."""
    if isinstance(scenario, Mapping):
        return "dict", dict(scenario)
    if isinstance(scenario, os.PathLike):
        return "path", os.fspath(scenario)
    if isinstance(scenario, str):
        # TOML text has a newline or an '=' ; a path has neither.
        if "\n" in scenario or "=" in scenario:
            return "text", scenario
        return "path", scenario
    raise ConfigError(
        f"scenario: expected a path, TOML text or a dict, not {type(scenario).__name__}"
    )


def _coefficients(x: Any, name: str) -> list:
    """A 1-D list of floats from a list, tuple or numpy array (a singleton
    nesting such as python-control's SISO ``num[0][0]`` is unwrapped)."""
    a = x
    while isinstance(a, (list, tuple)) and len(a) == 1 and isinstance(a[0], (list, tuple, np.ndarray)):
        a = a[0]
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError) as e:
        raise ConfigError(f"{name}: not a list of numbers ({e})") from None
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ConfigError(f"{name}: a 1-D list of coefficients is needed (shape {arr.shape})")
    return arr.tolist()


class Certificate:
    """A KYP certificate: ``P`` (numpy array) with ``A'PA - P < 0`` and the
    SPR conditions, and the residual of the checked inequality."""

    def __init__(self, d: Mapping[str, Any]):
        self.p = np.array(d["p"], dtype=float)
        self.residual = d["residual"]

    def to_dict(self) -> Dict[str, Any]:
        return {"p": self.p.tolist(), "residual": self.residual}

    def __repr__(self) -> str:
        return f"Certificate(p={self.p!r}, residual={self.residual!r})"


class SprResult:
    """The verdict of :func:`spr`: the attributes are the fields of
    ``dtfel spr --json`` (``stable``, ``spectral_radius``, ``positive_real``,
    ``strictly_positive_real``, ``min_re``, ``theta_at_min``, ``certificate``)."""

    _fields = (
        "stable",
        "spectral_radius",
        "positive_real",
        "strictly_positive_real",
        "min_re",
        "theta_at_min",
        "certificate",
    )

    def __init__(self, d: Mapping[str, Any]):
        self._raw = dict(d)
        for k in self._fields:
            setattr(self, k, d.get(k))
        if d.get("certificate") is not None:
            self.certificate = Certificate(d["certificate"])

    def to_dict(self) -> Dict[str, Any]:
        """The ``spr --json`` object."""
        return json.loads(json.dumps(self._raw))

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={getattr(self, k)!r}" for k in self._fields[:-1])
        return f"SprResult({inner}, certificate={'yes' if self.certificate else None})"


def spr(num: Any, den: Any = None) -> SprResult:
    """Exact PR/SPR test of ``H(z) = num/den`` (descending powers of z).

    ``spr(sys)`` takes any object with python-control's ``num``, ``den`` and
    ``dt`` (a discrete ``control.TransferFunction``, SISO).

    >>> v = spr([1.0, 0.2], [1.0, -0.5])
    >>> v.stable, v.strictly_positive_real
    (True, True)
    >>> v.certificate.p.shape
    (1, 1)
    """
    if den is None:
        sys = num
        if not (hasattr(sys, "num") and hasattr(sys, "den")):
            raise ConfigError("spr: give num and den, or a system with num and den")
        dt = getattr(sys, "dt", True)
        if dt is None or dt is False or (not isinstance(dt, bool) and dt == 0):
            raise ConfigError("dt: the system is continuous-time; dtfel tests discrete systems")
        n, d = sys.num, sys.den
        if isinstance(n, (list, tuple)) and len(n) and isinstance(n[0], (list, tuple)):
            if len(n) != 1 or len(n[0]) != 1:
                raise ConfigError("num: a SISO system is needed")
            n, d = n[0][0], d[0][0]
        num, den = n, d
    return SprResult(json.loads(_dtfel.spr_json(_coefficients(num, "num"), _coefficients(den, "den"))))


def gains(gains: Sequence[float], d: Union[str, float] = "paper") -> Dict[str, Any]:
    """One gain vector ``K1..Km`` (K1 on the oldest error sample): the object of
    ``dtfel gains --gains .. --json`` (Schur, poles, d, d*, PR, SPR, the paper's
    conditions for m = 2, the certificate ``P`` as a numpy array).

    >>> g = gains([0.8, 1.0])
    >>> g["schur"], round(g["d"], 12)
    (True, 0.25)
    """
    out = json.loads(_dtfel.gains_json(_coefficients(gains, "gains"), str(d)))
    if out.get("certificate"):
        out["certificate"]["p"] = np.array(out["certificate"]["p"], dtype=float)
    return out


def regions(kp: Any, kd: Any, d: Union[str, float] = "paper") -> Dict[str, np.ndarray]:
    """The exact regions over the ``(Kp, Kd)`` grid ``kd x kp``: a dict of 2-D
    boolean arrays ``schur, paper, pr, spr`` indexed ``[i_kd, i_kp]``.

    >>> import numpy as np
    >>> r = regions(np.linspace(-1, 1, 5), np.linspace(-2, 2, 3))
    >>> r["schur"].shape
    (3, 5)
    """
    kp = np.asarray(kp, dtype=float).ravel()
    kd = np.asarray(kd, dtype=float).ravel()
    cols = _dtfel.regions(kp.tolist(), kd.tolist(), str(d))
    shape = (kd.size, kp.size)
    return {k: c.reshape(shape) for k, c in zip(("schur", "paper", "pr", "spr"), cols)}


def design(taps: int, d: Union[str, float] = "paper", require: str = "spr") -> Dict[str, Any]:
    """Gains with ``taps`` taps meeting ``require`` (``schur``, ``pr``, ``spr``)
    with the largest margin: the object of ``dtfel design --json``.

    >>> r = design(2, d="spr", require="spr")
    >>> r["verified"]
    True
    """
    return json.loads(_dtfel.design_json(int(taps), str(d), str(require)))


class Run:
    """A simulation: ``summary`` (the ``summary.json`` object), ``trace`` (a
    dict of numpy arrays by ``trace.csv`` column; an empty CSV cell is NaN)
    and ``outcome`` (``"completed"`` or ``"diverged"``)."""

    def __init__(self, summary: Dict[str, Any], trace: Dict[str, np.ndarray]):
        self.summary = summary
        self.trace = trace

    @property
    def outcome(self) -> str:
        return self.summary["outcome"]

    def to_pandas(self):
        """The trace as a ``pandas.DataFrame`` (pandas must be installed)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_pandas needs pandas: pip install pandas") from e
        return pd.DataFrame(self.trace)

    def __repr__(self) -> str:
        s = self.summary
        return f"Run(outcome={s['outcome']!r}, steps={s['steps']}, rms_error={s['rms_error']!r})"


def simulate(scenario: Scenario) -> Run:
    """Simulates a scenario: a path, TOML text, or a dict of the scenario schema.

    Every plant family the command line runs: the normal form, and
    ``discrete`` or ``continuous`` plants (docs/plants.md), whose trace has
    the columns of their ``trace.csv`` (per-channel names for several
    channels, ``state_NAME`` per state; an empty cell is NaN).

    >>> run = simulate({"steps": 200, "plant": {"order": 1, "known": "-0.5*x1",
    ...     "basis": ["sin(u1)"], "theta": [0.1]},
    ...     "reference": {"kind": "sine", "amplitude": 1.0, "period": 100},
    ...     "controller": {"law": "composite", "gains": [0.8, 1.0]}})
    >>> run.outcome
    'completed'
    >>> sorted(run.trace)[:3]
    ['V', 'dV', 'e']
    >>> disc = simulate({"steps": 100, "plant": {"kind": "discrete", "states": ["x1"],
    ...     "inputs": ["u1"], "outputs": ["x1"], "params": {"a": 0.5},
    ...     "next": ["a*sin(x1) + u1"]},
    ...     "reference": [{"kind": "sine", "amplitude": 1.0, "period": 50}],
    ...     "controller": {"law": "fel", "alpha": -0.5, "relative_degree": [1],
    ...         "gains": [[0.5]], "gamma": 0.05, "feedforward": ["r1[k+1]"],
    ...         "regressor": [["-sin(y1[k])"]]}})
    >>> disc.outcome, list(disc.trace)[-2:]
    ('completed', ['dV', 'state_x1'])
    """
    kind, value = _source(scenario)
    summary, names, k, cols = _dtfel.simulate(kind, value)
    trace = {"k": k}
    trace.update(zip(names[1:], cols))
    return Run(json.loads(summary), trace)


def sweep(
    scenario: Scenario,
    kp: Any,
    kd: Any,
    tol: float = 1e-2,
    channel: Optional[int] = None,
) -> Dict[str, np.ndarray]:
    """The full simulation at every point of a ``(Kp, Kd)`` grid: a dict of
    numpy arrays with ``map.csv``'s columns (``kp, kd, outcome, rms_tail,
    diverged_at, growth_rate``; NaN for an empty cell), row-major over
    ``kd, kp`` as ``dtfel sweep`` writes them. ``kp`` and ``kd`` are
    ``"LO:HI:N"`` or ``(lo, hi, n)``; ``tol`` is the converged tolerance
    (``--tol``).

    Every scenario kind ``dtfel sweep`` takes: the normal form with one
    channel or several, and ``discrete`` or ``continuous`` plants. With
    several channels ``channel`` (1-based, the command line's ``--channel``)
    says whose two gains ``K1 = Kp``, ``K2 = Kd`` are swept, the other
    channels keeping theirs, and a point's outcome is the worst of its
    channels; it is required then and refused with one channel. The swept
    channel must have exactly two taps.

    >>> m = sweep("scenarios/mimo-normal-form.toml", "0:1:3", "0.5:1.5:3", channel=2)  # doctest: +SKIP
    >>> list(m)                                                                    # doctest: +SKIP
    ['kp', 'kd', 'outcome', 'rms_tail', 'diverged_at', 'growth_rate']
    """
    kind, value = _source(scenario)

    def axis(a, name):
        if isinstance(a, str):
            return a
        try:
            lo, hi, n = a
        except (TypeError, ValueError):
            raise ConfigError(f"{name}: expected 'LO:HI:N' or (lo, hi, n)") from None
        return f"{float(lo)!r}:{float(hi)!r}:{int(n)}"

    if channel is not None and (isinstance(channel, bool) or not isinstance(channel, (int, np.integer))):
        raise ConfigError(f"channel: a channel number 1..p, not {channel!r}")
    kp_, kd_, out, rms, div, rate = _dtfel.sweep(
        kind, value, axis(kp, "kp"), axis(kd, "kd"), float(tol), None if channel is None else int(channel)
    )
    return {
        "kp": kp_,
        "kd": kd_,
        "outcome": np.array(out, dtype=object),
        "rms_tail": rms,
        "diverged_at": div,
        "growth_rate": rate,
    }


def _vary_list(vary: Mapping[str, str]):
    if not isinstance(vary, Mapping) or not vary:
        raise ConfigError("vary: a dict {field path: 'LO:HI:N' | 'U(LO,HI)' | 'N(MU,SD)'}")
    return [(str(k), str(v)) for k, v in vary.items()]


def _study_columns(d: Dict[str, Any]) -> Dict[str, np.ndarray]:
    d = dict(d)
    d.pop("points", None)
    d.pop("index", None)
    d["outcome"] = np.array(d["outcome"], dtype=object)
    return d


def study(
    scenario: Scenario,
    vary: Mapping[str, str],
    samples: Optional[int] = None,
    seed: int = 0,
    tol: float = 1e-2,
) -> Dict[str, np.ndarray]:
    """A robustness study: the scenario simulated at every point of a grid over
    numeric fields (``vary={"plant.theta[0]": "0.05:0.2:4"}``) or at seeded
    random samples (``{"controller.gamma": "U(0.05,0.2)"}`` with ``samples``).
    Returns ``study.csv``'s columns as numpy arrays, in the CLI's order (the
    last field of a grid varies fastest).

    Every scenario kind ``dtfel study`` takes: the normal form with one
    channel or several (``controller.gains[1][0]``), and ``discrete`` or
    ``continuous`` plants (``plant.params.a1``, ``disturbance[0].amplitude``);
    with several channels a point's outcome and ``rms_tail`` are its worst
    channel's and ``max_abs_error`` is over every channel, as in ``study.csv``.

    >>> s = study("scenarios/s1.toml", {"controller.gamma": "0.05:0.2:4"})  # doctest: +SKIP
    >>> list(s)[:2]                                                       # doctest: +SKIP
    ['controller.gamma', 'outcome']
    """
    kind, value = _source(scenario)
    d = _dtfel.study(kind, value, _vary_list(vary), None if samples is None else int(samples), int(seed), float(tol), 0, 1)
    return _study_columns(d)


def _study_shard(scenario, vary, samples, seed, tol, index, count):
    """One shard of a study (points ``index`` mod ``count``), with their indices."""
    kind, value = _source(scenario)
    return _dtfel.study(kind, value, _vary_list(vary), None if samples is None else int(samples), int(seed), float(tol), int(index), int(count))
