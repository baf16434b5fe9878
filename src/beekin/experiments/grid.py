"""A study's design: the full-factorial :class:`Grid` over one solver's parameters, the paper's
grid (:func:`paper_grid`) and grid files (:func:`load_grid`). Shared by study.py and study_store.py."""

from __future__ import annotations

import itertools
import json
import math
import os
import re
try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10: the tomli backport (a core dependency there)
    import tomli as tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..exceptions import BeekinError, InvalidInputError, InvalidParameterError
from ..solvers import get_solver

__all__ = ["Grid", "paper_grid", "load_grid", "check_grid"]


@dataclass(frozen=True)
class Grid:
    """A full-factorial grid over one solver's hyper-parameters.

    Attributes:
        solver: registry name of the solver ("mabc", ...).
        factors: ((name, (v1, v2, ...)), ...) in the order the sets are enumerated (the last factor
            varies fastest).
        fixed: ((name, value), ...) parameters held constant in every set (others keep their defaults).
    """

    solver: str
    factors: tuple[tuple[str, tuple], ...]
    fixed: tuple[tuple[str, Any], ...] = ()

    @property
    def factor_names(self) -> list[str]:
        return [name for name, _ in self.factors]

    def __len__(self) -> int:
        return math.prod(len(values) for _, values in self.factors)

    def sets(self) -> list[dict[str, Any]]:
        """One dict per set (length len(self)): the factor values of that set, factors in order."""
        names = self.factor_names
        return [dict(zip(names, combo)) for combo in itertools.product(*(v for _, v in self.factors))]

    def params(self, levels: dict[str, Any]) -> dict[str, Any]:
        """The keyword parameters of a set: fixed values, then the set's factor values."""
        return {**dict(self.fixed), **levels}

    def to_dict(self) -> dict[str, Any]:
        return {"solver": self.solver, "factors": [[n, list(v)] for n, v in self.factors],
                "fixed": [[n, v] for n, v in self.fixed]}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> "Grid":
        return cls(data["solver"], tuple((n, tuple(v)) for n, v in data["factors"]),
                   tuple((n, v) for n, v in data["fixed"]))


def paper_grid() -> Grid:
    """Table 2's design: NP {10,16,20,26,30} x MCN {50,100,150,200} x limit {40,60,80,100} x
    MR {0.3,...,0.9} = 560 sets of the modified ABC (SN 13, SF 2: Table 3)."""
    return Grid("mabc", (
        ("np", (10, 16, 20, 26, 30)),
        ("mcn", (50, 100, 150, 200)),
        ("limit", (40, 60, 80, 100)),
        ("mr", tuple(round(0.3 + 0.1 * i, 1) for i in range(7))),
    ))


# --------------------------------------------------------------------------------------------
# Grid files
# --------------------------------------------------------------------------------------------

def _key_line(text: str, key: str, json_file: bool) -> int | None:
    """1-based line where `key` is assigned in a TOML/JSON text, or None."""
    pattern = rf'"{re.escape(key)}"\s*:' if json_file else rf'^\s*"?{re.escape(key)}"?\s*='
    for number, line in enumerate(text.splitlines(), start=1):
        if re.search(pattern, line):
            return number
    return None


def _where(path: Path, text: str, key: str, json_file: bool) -> str:
    line = _key_line(text, key, json_file)
    return f"{path}, line {line}, key {key!r}" if line else f"{path}, key {key!r}"


def check_grid(grid: Grid, where: Callable[[str], str]) -> None:
    """Build every set's parameters once, so a bad value fails before anything runs."""
    try:
        cls = get_solver(grid.solver)
    except BeekinError as exc:
        raise InvalidInputError(f"{where('solver')}: {exc}") from None
    valid = cls.Params.names()
    for name, value in grid.fixed:  # each fixed value alone, so an error names its own key
        if name in valid and not isinstance(value, bool) and isinstance(value, (int, float)):
            try:
                cls.Params.from_mapping({name: value}, solver=grid.solver)
            except BeekinError as exc:
                raise InvalidParameterError(f"{where(name)}: {exc}") from None
    seen = set()
    for name, values in [*grid.factors, *((n, (v,)) for n, v in grid.fixed)]:
        if name not in valid:
            raise InvalidParameterError(
                f"{where(name)}: unknown parameter {name!r} for solver {grid.solver}; valid: {', '.join(valid)}")
        if name in seen:
            raise InvalidInputError(f"{where(name)}: parameter {name!r} is both a factor and fixed; name it once")
        seen.add(name)
        for value in values:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InvalidParameterError(f"{where(name)}: value {value!r} is not a number")
            try:
                cls.Params.from_mapping({**dict(grid.fixed), name: value}, solver=grid.solver)
            except BeekinError as exc:
                raise InvalidParameterError(f"{where(name)}: {exc}") from None
    for levels in grid.sets():  # cross-field checks of whole sets
        try:
            cls.Params.from_mapping(grid.params(levels), solver=grid.solver)
        except BeekinError as exc:
            raise InvalidParameterError(f"{where(grid.factor_names[0])}: set {levels}: {exc}") from None


def load_grid(source: str | os.PathLike) -> Grid:
    """'paper' or a TOML/JSON grid file -> Grid.

    File layout (TOML; JSON the same keys)::

        solver = "mabc"            # optional, default "mabc"
        [factors]                  # each a non-empty list of numbers: the full factorial of all lists
        np = [10, 20]
        mr = [0.3, 0.6, 0.9]
        [fixed]                    # optional: parameters held constant (others keep their defaults)
        sn = 13

    Errors name the file, the line and the key.
    """
    if str(source) == "paper":
        return paper_grid()
    path = Path(source)
    from .._files import load_json, read_text

    if not path.is_file():
        raise InvalidInputError(f"cannot read grid file {path}: no such file; give 'paper' or a .toml/.json file")
    text = read_text(path, InvalidInputError, "grid file")  # bounded size, UTF-8 or a clear error
    json_file = path.suffix.lower() == ".json"
    if json_file:
        try:
            data = load_json(text)
        except json.JSONDecodeError as exc:
            raise InvalidInputError(f"{path}, line {exc.lineno}: malformed JSON: {exc.msg}") from None
        except RecursionError:
            raise InvalidInputError(f"{path}: malformed JSON: nested too deeply") from None
        except ValueError as exc:  # an integer of more digits than Python converts
            raise InvalidInputError(f"{path}: malformed JSON: {exc}") from None
    else:
        try:
            data = tomllib.loads(text)
        except (tomllib.TOMLDecodeError, ValueError) as exc:
            hint = "" if path.suffix.lower() == ".toml" else " (a grid file is TOML, or JSON named .json)"
            raise InvalidInputError(f"{path}: malformed TOML{hint}: {exc}") from None
        except RecursionError:
            raise InvalidInputError(f"{path}: malformed TOML: nested too deeply") from None
    where = lambda key: _where(path, text, key, json_file)  # noqa: E731
    if not isinstance(data, dict):
        raise InvalidInputError(f"{path}: a grid file holds a table with 'factors' (and optional 'solver', 'fixed')")
    unknown = [k for k in data if k not in ("solver", "factors", "fixed")]
    if unknown:
        raise InvalidInputError(f"{where(unknown[0])}: unknown key; allowed: solver, factors, fixed")
    solver = data.get("solver", "mabc")
    if not isinstance(solver, str):
        raise InvalidInputError(f"{where('solver')}: solver must be a name such as \"mabc\"; got {solver!r}")
    factors = data.get("factors")
    if not isinstance(factors, dict) or not factors:
        raise InvalidInputError(f"{path}: 'factors' must be a table of parameter = [values, ...] with at least one entry")
    fixed = data.get("fixed", {})
    if not isinstance(fixed, dict):
        raise InvalidInputError(f"{where('fixed')}: 'fixed' must be a table of parameter = value")
    out = []
    for name, values in factors.items():
        if not isinstance(values, list) or not values:
            raise InvalidInputError(f"{where(name)}: a factor must be a non-empty list of values; got {values!r}")
        for value in values:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InvalidParameterError(f"{where(name)}: value {value!r:.80} is not a number")
        if len(set(values)) != len(values):
            raise InvalidInputError(f"{where(name)}: the values of a factor must be distinct; got {values}")
        out.append((name, tuple(values)))
    for name, value in fixed.items():
        if isinstance(value, (list, dict)):
            raise InvalidInputError(f"{where(name)}: a fixed parameter takes one value; put lists under [factors]")
    grid = Grid(solver, tuple(out), tuple(fixed.items()))
    check_grid(grid, where)
    return grid
