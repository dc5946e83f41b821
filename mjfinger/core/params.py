"""Constants with provenance: load mjfinger/data/parameters.toml, dotted keys, overrides.

Every leaf of the parameters file is a table ``{value, unit, status, source[, range,
choices]}``. Keys are dotted paths (``model.K_N_per_m``, ``model.pcsa_m2.FDS``,
``excursion.FDP.pip_d``). Values are stored in the unit named (mm and degrees where
a paper table is copied); :meth:`ParameterSet.si` converts to SI at the point of use.
"""

from __future__ import annotations

import argparse
import dataclasses
import difflib
import math
import re
import tomllib
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

from mjfinger.core.errors import InputFileError, ParameterError, UserError

STATUSES = ("paper", "public", "model", "derived", "calibrated", "estimate")

# Factor from the stored unit to SI. Units not listed are already SI or dimensionless.
_TO_SI = {
    "mm": 1e-3,
    "mm/rad": 1e-3,
    "mm/rad^2": 1e-3,
    "deg": math.pi / 180.0,
    "cm^2": 1e-4,
}


@dataclasses.dataclass(frozen=True)
class Param:
    """One constant: value in `unit`, where it comes from and how sure we are."""

    key: str
    value: Any
    unit: str
    status: str
    source: str
    range: tuple[float, float] | None = None
    choices: tuple[str, ...] | None = None
    domain: tuple[float, float] | None = None  # physical domain [lo, hi] in `unit`
    interval: bool = False  # a [lo, hi] pair: lo <= hi
    sweep: bool = True  # False: an option, not an uncertain number (sweeps and calibration leave it alone)

    def si(self) -> Any:
        """Value converted to SI (m, rad, m^2); lists element-wise."""
        factor = _TO_SI.get(self.unit, 1.0)
        if isinstance(self.value, bool) or isinstance(self.value, str):
            return self.value
        if isinstance(self.value, (list, tuple)):
            return [v * factor for v in self.value]
        return self.value * factor

    def summary(self) -> dict[str, Any]:
        """The summary.json entry: value, unit, source, status."""
        out = {"value": self.value, "unit": self.unit, "source": self.source, "status": self.status}
        if self.range is not None:
            out["range"] = list(self.range)
        return out


def _is_leaf(node: Any) -> bool:
    return isinstance(node, dict) and "value" in node and "unit" in node


def _flatten(node: Mapping[str, Any], prefix: str, origin: str) -> Iterable[Param]:
    for name, child in node.items():
        key = f"{prefix}.{name}" if prefix else name
        if _is_leaf(child):
            status = child.get("status")
            if status not in STATUSES:
                raise ParameterError(f"{origin}: parameter '{key}' has status {status!r}; expected one of {', '.join(STATUSES)}")
            if not child.get("source"):
                raise ParameterError(f"{origin}: parameter '{key}' has no source")
            rng = child.get("range")
            choices = child.get("choices")
            domain = child.get("domain")
            if domain is not None and not (isinstance(domain, list) and len(domain) == 2 and domain[0] <= domain[1]):
                raise ParameterError(f"{origin}: parameter '{key}' has domain {domain!r}; expected [lo, hi]")
            yield Param(
                key=key,
                value=child["value"],
                unit=child["unit"],
                status=status,
                source=child["source"],
                range=tuple(rng) if rng is not None else None,
                choices=tuple(choices) if choices is not None else None,
                domain=tuple(domain) if domain is not None else None,
                interval=bool(child.get("interval", False)),
                sweep=bool(child.get("sweep", True)),
            )
        elif isinstance(child, dict):
            yield from _flatten(child, key, origin)
        else:
            raise ParameterError(f"{origin}: '{key}' is not a parameter table with value/unit/status/source")


Domain = tuple[float, float, str, str]  # lo, hi, unit, why


def check_value(key: str, value: Any, domain: tuple[float, float] | None, unit: str, *, interval: bool = False,
                origin: str = "", why: str = "") -> None:
    """Raise ParameterError when a number (or each number of a list) lies outside its
    physical domain [lo, hi] [unit], is not finite, or an interval pair is reversed."""
    where = f"{origin}: " if origin else ""
    unit = "" if unit == "-" else unit
    values = value if isinstance(value, (list, tuple)) else [value]
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return
        if not math.isfinite(v):
            raise ParameterError(f"{where}{key} = {v!r}: expected a finite number in {unit}")
        if domain is not None and not (domain[0] <= v <= domain[1]):
            raise ParameterError(f"{where}{key} = {v:g}{' ' + unit if unit else ''} is outside its physical domain [{domain[0]:g}, {domain[1]:g}]"
                                 f"{' ' + unit if unit else ''}" + (f" ({why})" if why else ""))
    if interval and len(values) == 2 and values[0] > values[1]:
        raise ParameterError(f"{where}{key} = {list(values)}: expected [low, high] with low <= high")


class ParameterSet:
    """An immutable mapping of dotted key -> :class:`Param`, with the physical domains
    of the keys experiment files define (`domains`: key -> (lo, hi, unit, why))."""

    def __init__(self, params: Mapping[str, Param], domains: Mapping[str, Domain] | None = None,
                 checked: frozenset[str] = frozenset()):
        self._params = dict(params)
        self._domains = dict(domains or {})
        self._checked = checked  # keys whose values are known to lie in their domains (check_all need not look again)

    @property
    def domains(self) -> dict[str, Domain]:
        """The physical domains of the keys experiment files define, a copy: key -> (lo, hi, unit, why)."""
        return dict(self._domains)

    def domain_of(self, key: str, p: Param | None = None) -> tuple[float, float] | None:
        """The physical domain [lo, hi] of a key, in its unit (None if it has none);
        p: the key's Param, if not this set's own (a new value being checked)."""
        p = p if p is not None else self._params.get(key)
        if p is not None and p.domain is not None:
            return p.domain
        d = self._domains.get(key)
        return (d[0], d[1]) if d else None

    def check(self, key: str, origin: str = "") -> None:
        """Refuse a value outside the key's physical domain (ParameterError)."""
        self._check_param(self[key], origin)

    def _check_param(self, p: Param, origin: str) -> None:
        key = p.key
        d = self._domains.get(key)
        if d is not None and p.unit != d[2]:
            raise ParameterError(f"{origin or p.source}: '{key}' is in {p.unit!r}; mjfinger expects {d[2]!r}")
        check_value(key, p.value, self.domain_of(key, p), p.unit, interval=p.interval, origin=origin, why=d[3] if d else "")

    def check_all(self, origin: str = "") -> None:
        """Every value in its domain, and the cross-conditions: each alpha prior inside
        its bounds."""
        for key in self._params:
            if key not in self._checked:  # (a sweep's case: only the keys it sets are new)
                self.check(key, origin)
        for a in ("LU", "UI", "LE"):
            kb, kp = f"model.alpha_bounds.{a}", f"model.alpha_prior.{a}"
            if kb in self and kp in self:
                lo, hi = self.value(kb)
                if not lo <= self.value(kp) <= hi:
                    raise ParameterError(f"{origin + ': ' if origin else ''}{kp} = {self.value(kp):g} lies outside "
                                         f"{kb} = [{lo:g}, {hi:g}]")
        self._checked = frozenset(self._params)

    def learn_checks(self, other: ParameterSet) -> None:
        """Mark as checked each key whose Param is the very object `other` has checked under
        the same domains (a sweep's cases start from one set: what one case checked, the
        next need not check again)."""
        if other._domains == self._domains:
            self._checked = self._checked | frozenset(
                k for k in other._checked if self._params.get(k) is other._params.get(k))

    def __contains__(self, key: str) -> bool:
        return key in self._params

    def __getitem__(self, key: str) -> Param:
        try:
            return self._params[key]
        except KeyError:
            raise ParameterError(self._unknown_message(key, "parameter")) from None

    def keys(self) -> list[str]:
        """Every parameter's dotted key, in the set's order."""
        return list(self._params)

    def value(self, key: str) -> Any:
        """The value in its stored unit."""
        return self[key].value

    def si(self, key: str) -> Any:
        """The value in SI units."""
        return self[key].si()

    def group(self, prefix: str) -> dict[str, Param]:
        """All parameters under `prefix.` keyed by the rest of the key."""
        n = len(prefix) + 1
        return {k[n:]: p for k, p in self._params.items() if k.startswith(prefix + ".")}

    def summary(self) -> dict[str, dict[str, Any]]:
        """summary.json's "parameters": key -> Param.summary() (value, unit, source, status), sorted by key."""
        return {k: p.summary() for k, p in sorted(self._params.items())}

    def _unknown_message(self, key: str, what: str) -> str:
        close = difflib.get_close_matches(key, self._params.keys(), n=3, cutoff=0.6)
        hint = f"; did you mean {', '.join(close)}?" if close else "; see mjfinger/data/parameters.toml for the keys"
        return f"unknown {what} '{key}'{hint}"

    def with_overrides(self, overrides: Mapping[str, Any], *, origin: str = "--set",
                       status: str | None = None) -> ParameterSet:
        """A copy with values replaced. Values may be strings (parsed as TOML values,
        bare words as strings) or Python values; types must match the default's.

        Overridden parameters keep the default's unit, with the origin noted in
        `source`; `status` (e.g. "derived") replaces theirs when given.
        """
        new = dict(self._params)
        for key, raw in overrides.items():
            if key not in new:
                raise ParameterError(f"{origin}: " + self._unknown_message(key, "parameter key"))
            old = new[key]
            value = _coerce(raw, old, origin)
            new[key] = dataclasses.replace(old, value=value, source=f"{origin} (default {old.value!r}: {old.source})",
                                           status=status or old.status)
            self._check_param(new[key], origin)  # in order: the first bad override is the one reported
        return ParameterSet(new, self._domains, self._checked | frozenset(overrides))


MAX_TOML_BYTES = 1_000_000  # an experiment or sweep file is a page of settings, not data
MAX_TOML_DEPTH = 32  # tables and arrays nested deeper than this are not a settings file


def parse_toml(text: str, origin: str, what: str = "file", *, error: type[Exception] | None = None) -> dict[str, Any]:
    """The one TOML reader of experiment, sweep and parameter files: bad TOML, a huge
    file or absurd nesting is an InputFileError (or `error`) naming `origin`, never a crash."""
    failure = error or InputFileError  # the class raised below
    if len(text) > MAX_TOML_BYTES:
        raise failure(f"{origin}: {len(text):,} characters; a {what} is expected to be under {MAX_TOML_BYTES:,}")
    if _nesting(text) > MAX_TOML_DEPTH:
        raise failure(f"{origin}: brackets nested more than {MAX_TOML_DEPTH} deep; expected a {what}")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise failure(f"{origin}: not valid TOML ({exc})") from None
    except RecursionError:
        raise failure(f"{origin}: nested too deeply; expected a {what}") from None


def read_toml(path: Path, what: str = "file") -> dict[str, Any]:
    """parse_toml of a file; a missing or binary file is an InputFileError."""
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise InputFileError(f"{path}: is a folder; expected a {what}") from None
    except UnicodeDecodeError:
        raise InputFileError(f"{path}: not a text file; expected a {what}") from None
    except OSError as exc:
        raise InputFileError(f"{path}: cannot be read ({exc.strerror})") from None
    return parse_toml(text, str(path), what)


def _nesting(text: str) -> int:
    """Deepest bracket nesting of a text (an upper bound on TOML's; strings included)."""
    depth = deepest = 0
    for ch in text:
        if ch in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif ch in "]}":
            depth = max(depth - 1, 0)
    return deepest


_PLAIN_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|[+-]?(?:inf|nan|infinity)", re.ASCII | re.IGNORECASE)


def plain_float(text: str) -> float | None:
    """The number a user typed, when it is a plain decimal number (ASCII digits, an
    optional sign, point and exponent: 45, -0.5, 3e5; inf and nan for the caller to
    refuse), else None. Python's float() also reads 4_5 and Arabic-Indic digits as 45."""
    text = text.strip()
    return float(text) if _PLAIN_NUMBER.fullmatch(text) else None


def option_number(text: str | None, option: str, lo: float, hi: float, what: str) -> float | None:
    """A command-line option's number (`what`, e.g. 'a bandwidth in Hz'), a plain decimal
    inside (lo, hi], or None when the option was not given; else a UserError naming it."""
    x = None if text is None else plain_float(text)
    if text is not None and (x is None or not (lo < x <= hi)):
        raise UserError(f"{option} {text!r}: expected {what} as a plain decimal number in ({lo:g}, {hi:g}]")
    return x


def plain_int(text: str) -> int:
    """An argparse type: a whole number typed as plain ASCII digits with an optional sign
    (int() also reads 4_5 and Arabic-Indic digits as 45, and ' 7 ')."""
    if not re.fullmatch(r"[+-]?[0-9]+", text):
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number (ASCII digits)")
    return int(text)


def plain_seed(text: str) -> int:
    """An argparse type: a random seed, a whole number >= 0 (numpy's generators refuse
    a negative one with a ValueError deep inside)."""
    value = plain_int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: a seed is a whole number >= 0")
    return value


def plain_count(text: str) -> int:
    """An argparse type: a count of at least 1 (starts, samples)."""
    value = plain_int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a whole number >= 1")
    return value


def _parse_text(text: str) -> Any:
    if _nesting(text) > MAX_TOML_DEPTH:
        raise ParameterError(f"--set value nested more than {MAX_TOML_DEPTH} deep: {text[:40]!r}...")
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except (tomllib.TOMLDecodeError, RecursionError):
        return text  # a bare word, e.g. --set model.moment_arm_source=fixed


def _coerce(raw: Any, old: Param, origin: str) -> Any:
    value = _parse_text(raw.strip()) if isinstance(raw, str) else raw
    want = old.value
    where = f"{origin}: {old.key}"
    if old.choices is not None:
        if value not in old.choices:
            raise ParameterError(f"{where}={raw!r}: expected one of {', '.join(old.choices)}")
        return value
    if isinstance(want, bool):
        if isinstance(value, str) and value.lower() in ("true", "false", "yes", "no", "on", "off", "1", "0"):
            value = value.lower() in ("true", "yes", "on", "1")
        if not isinstance(value, bool):
            raise ParameterError(f"{where}={raw!r}: expected true or false")
        return value
    if isinstance(want, (int, float)):
        if isinstance(raw, str) and isinstance(value, (int, float)) and not isinstance(value, bool) \
                and plain_float(raw) is None:  # TOML reads 4_5, 0x2d and 0o55 as 45
            raise ParameterError(f"{where}={raw!r}: expected a plain decimal number in {old.unit} (e.g. 45, 0.5, 3e5)")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ParameterError(f"{where}={raw!r}: expected a finite number in {old.unit}")
        return float(value)
    if isinstance(want, list):
        if (
            not isinstance(value, list)
            or len(value) != len(want)
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in value)
        ):
            raise ParameterError(f"{where}={raw!r}: expected a list of {len(want)} finite numbers like {want}")
        return [float(v) for v in value]
    if isinstance(want, str):
        if not isinstance(value, str):
            raise ParameterError(f"{where}={raw!r}: expected a word")
        return value
    raise ParameterError(f"{where}: cannot override a value of type {type(want).__name__}")


_DEFAULTS: ParameterSet | None = None


def load_defaults(path: str | Path | None = None) -> ParameterSet:
    """Load the parameters file (the packaged one unless `path` is given). The packaged
    file is parsed once per process (a ParameterSet is immutable: overrides make a new one)."""
    global _DEFAULTS
    if path is None:
        if _DEFAULTS is None:
            _DEFAULTS = _load_defaults(None)
        return _DEFAULTS
    return _load_defaults(path)


def _load_defaults(path: str | Path | None) -> ParameterSet:
    if path is None:
        text = resources.files("mjfinger.data").joinpath("parameters.toml").read_text()
        origin = "mjfinger/data/parameters.toml"
    else:
        origin = str(path)
        text = Path(path).read_text()
    tree = parse_toml(text, origin, "parameters file", error=ParameterError)
    domains: dict[str, Domain] = {}
    for key, d in tree.pop("domains", {}).items():
        try:
            (lo, hi), unit, why = d["domain"], d["unit"], d["why"]
        except (KeyError, TypeError, ValueError):
            raise ParameterError(f"{origin}: [domains] '{key}' needs domain = [lo, hi], unit and why") from None
        domains[key] = (float(lo), float(hi), str(unit), str(why))
    params = ParameterSet({p.key: p for p in _flatten(tree, "", origin)}, domains)
    params.check_all(origin)
    return params


def parse_sets(items: list[str] | None) -> dict[str, str]:
    """`--set KEY=VALUE` options -> {KEY: VALUE} (the values as given; UserError on a malformed one)."""
    out = {}
    for item in items or []:
        if "=" not in item:
            raise UserError(f"--set {item!r}: expected KEY=VALUE, e.g. --set hand.palm_elevation_deg=40")
        k, v = item.split("=", 1)
        if not k.strip():
            raise UserError(f"--set {item!r}: empty key")
        if k.strip() in out and out[k.strip()] != v:  # the last one silently won: which did the user mean?
            raise UserError(f"--set {item!r}: {k.strip()} is already set to {out[k.strip()]!r} by an earlier --set; "
                            "give each key once")
        out[k.strip()] = v
    return out
