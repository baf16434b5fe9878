"""Frozen, validated hyper-parameter dataclasses (one per solver), built from keyword or CLI strings."""

from __future__ import annotations

import dataclasses
import math
import numbers
from typing import Any, Mapping

from .._kernels.population import Stopping
from ..exceptions import InvalidParameterError


def param(default, *, low, high, low_open=False, high_open=False, integer=False,
          optional=False, doc: str = ""):
    """A dataclass field with its valid range: [low, high] (open ends with low_open / high_open).
    Every parameter has both ends: a count or size without a maximum would let one value ask for
    any amount of memory or time (the maximum is said in every error, and in `describe`)."""
    if low is None or high is None or not low <= high:
        raise TypeError(f"param({default!r}): give its range, low <= high (got low={low!r}, high={high!r})")
    return dataclasses.field(default=default, metadata={
        "low": low, "high": high, "low_open": low_open, "high_open": high_open,
        "integer": integer, "optional": optional, "doc": doc,
    })


def _shown(value) -> str:
    """A refused value as the error quotes it: its repr, at most 60 characters."""
    if isinstance(value, numbers.Integral) and abs(int(value)).bit_length() > 64:  # (repr of a huge int is slow or refused)
        try:
            return f"{float(value):.6g}"
        except OverflowError:
            return f"<an integer of {abs(int(value)).bit_length()} bits>"
    text = repr(value) if isinstance(value, (numbers.Real, str)) else f"<{type(value).__name__}>"
    return text if len(text) <= 60 else f"{text[:40]}... ({len(text)} characters)"


def _number(x) -> str:
    """A range end as written: whole numbers below 1e7 in full (10000000 would be 1e+07), others %g."""
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e7 else f"{x:g}"


def _range_text(meta) -> str:
    kind = "an integer" if meta["integer"] else "a number"
    left = "(" if meta["low_open"] else "["
    right = ")" if meta["high_open"] else "]"
    text = f"{kind} in {left}{_number(meta['low'])}, {_number(meta['high'])}{right}"
    return text + (" (or none)" if meta["optional"] else "")


@dataclasses.dataclass(frozen=True)
class SolverParams:
    """Base class: subclasses declare fields with `param(...)`; values are checked on creation.
    Every solver takes `time_limit` (seconds; a run stopped by it reports Status.TIME_LIMIT)."""

    time_limit: float | None = param(None, low=0.0, low_open=True, high=1e6, optional=True,
                                     doc="budget: seconds, checked once per cycle or descent; none = no limit")

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            meta = f.metadata
            if not meta:
                continue
            if value is None and meta["optional"]:
                continue
            if isinstance(value, bool) or type(value).__name__ == "bool_" or not isinstance(value, numbers.Real):
                raise InvalidParameterError(f"parameter {f.name}={_shown(value)} is not {_range_text(meta)}")
            if not isinstance(value, numbers.Integral):
                value = float(value)  # (numpy floats, fractions: as a float)
                if not math.isfinite(value):
                    raise InvalidParameterError(f"parameter {f.name}={value!r} must be finite: {_range_text(meta)}")
            if meta["integer"]:
                if not (isinstance(value, numbers.Integral) or value.is_integer()):
                    raise InvalidParameterError(f"parameter {f.name}={value!r} must be {_range_text(meta)}")
                value = int(value)  # (exact: the range check below needs no float of a huge integer)
            elif not isinstance(value, float):
                try:
                    value = float(value)
                except OverflowError:  # an integer beyond float range
                    raise InvalidParameterError(f"parameter {f.name}={_shown(value)} is out of range; it must be "
                                                f"{_range_text(meta)}") from None
            low, high = meta["low"], meta["high"]
            if (value <= low if meta["low_open"] else value < low) or (value >= high if meta["high_open"] else value > high):
                raise InvalidParameterError(f"parameter {f.name}={_shown(value)} is out of range; it must be "
                                            f"{_range_text(meta)}")
            object.__setattr__(self, f.name, value)
        self.check()

    def check(self) -> None:
        """Cross-field checks; subclasses override."""

    @classmethod
    def names(cls) -> list[str]:
        """Field names, the solver's own first and the shared ones (time_limit) last."""
        shared = [f.name for f in dataclasses.fields(SolverParams)]
        return [f.name for f in dataclasses.fields(cls) if f.name not in shared] + shared

    @classmethod
    def describe(cls) -> dict[str, str]:
        """name -> 'default; valid range; doc' for help texts."""
        return {
            f.name: f"default {f.default!r}; {_range_text(f.metadata)}; {f.metadata['doc']}"
            for f in dataclasses.fields(cls)
        }

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | None, *, solver: str = "") -> "SolverParams":
        """Build from a mapping; strings (from the CLI) are parsed; unknown names are an error."""
        values = dict(values or {})
        valid = cls.names()
        unknown = [k for k in values if k not in valid]
        if unknown:
            raise InvalidParameterError(
                f"unknown parameter {unknown[0]!r} for solver {solver or cls.__name__}; valid: {', '.join(valid)}"
            )
        parsed = {}
        for key, value in values.items():
            if isinstance(value, str):
                text = value.strip().lower()
                if text in ("none", "off", ""):
                    parsed[key] = None
                    continue
                try:
                    parsed[key] = float(value) if any(ch in text for ch in ".enaif") else int(value)
                except ValueError:
                    raise InvalidParameterError(f"parameter {key}={value!r} is not a number") from None
            else:
                parsed[key] = value
        return cls(**parsed)

    def to_dict(self) -> dict[str, Any]:
        # (not dataclasses.asdict: its deep copy costs ~60 us, more than a hybrid solve)
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}


def limit_of(time_limit: float | None) -> float:
    """A time_limit parameter in kernel form: seconds, or -1.0 for none."""
    return -1.0 if time_limit is None else float(time_limit)


def stopping(params, max_nfev: int | None = None) -> Stopping:
    """The kernels' Stopping record of a parameter set: its evaluation budget (none: 0), stop_tol
    (none: -1) and time_limit (none: -1)."""
    stop_tol = getattr(params, "stop_tol", None)
    return Stopping(0 if max_nfev is None else int(max_nfev), -1.0 if stop_tol is None else float(stop_tol),
                    limit_of(params.time_limit))
