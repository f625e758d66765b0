"""Faults of the robot: what breaks, named the same way in notebooks, the CLI and checkpoints.

A `Fault` is a small, frozen value with a string form (``kind:module[:value]``, modules
numbered from 1 as in the paper):

* ``reverse:j`` — module j's motor is reversed: commanding level l drives its limbs to the
  angle of level ``n_levels - 1 - l``.
* ``amplitude:j:f`` — module j's sweep (L) or lift (S) amplitude is reduced: its level
  angles shrink toward the middle of its range by the factor f in (0, 1].
* ``stuck:j:l`` — module j ignores its commands and holds level l.
* ``friction:f`` — the ground friction of every foot is multiplied by f, in
  (0, :data:`MAX_FRICTION_FACTOR`].

A fault lives in the robot, not in the controller: the simulators drive their motors from
the *faulty* level→angle table (`fault_table`), while the environment still quantizes the
measured angles with the nominal table, as a real robot's sensors would.

Several faults may act at once; on one module they apply in the order given (a module may
not get two faults of the same kind, and there is at most one friction fault).

>>> from multiped_lite.robot import RobotSpec
>>> f = Fault.parse("amplitude:4:0.5")
>>> f, str(f)
(Fault(kind='amplitude', module=4, value=0.5), 'amplitude:4:0.5')
>>> fault_table(RobotSpec(), [Fault.parse("reverse:2")])[1].tolist()
[-0.5, 0.0, 0.5]
>>> Fault.parse("reverse:7").check(RobotSpec())
Traceback (most recent call last):
...
ValueError: fault 'reverse:7': module 7 is out of range, the robot 'SLSLSL' has modules 1..6
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from multiped_lite.limits import check_choice
from multiped_lite.robot import RobotSpec

KINDS = ("reverse", "amplitude", "stuck", "friction")
MAX_FRICTION_FACTOR = 100.0
"""The largest friction factor: a hundred times the feet's friction is already far beyond any
ground (and beyond it the models' contact forces overflow)."""
_HAS_MODULE = {"reverse": True, "amplitude": True, "stuck": True, "friction": False}
_HAS_VALUE = {"reverse": False, "amplitude": True, "stuck": True, "friction": True}
_FORMS = {
    "reverse": "reverse:MODULE",
    "amplitude": "amplitude:MODULE:FACTOR",
    "stuck": "stuck:MODULE:LEVEL",
    "friction": "friction:FACTOR",
}


def _is_int(v) -> bool:
    return isinstance(v, int | np.integer) and not isinstance(v, bool | np.bool_)


@dataclass(frozen=True)
class Fault:
    """One fault: `kind` (see the module docstring), `module` (1-based), `value`.

    The constructor checks what holds for any robot (a known kind, a module index >= 1
    where the kind needs one, a finite value in range); `check` checks the fit to a robot.
    """

    kind: str
    module: int | None = None
    value: float | int | None = None

    def __post_init__(self) -> None:
        k = self.kind
        check_choice(k, "fault kind", KINDS)
        form = _FORMS[k]
        m = self.module
        if _HAS_MODULE[k]:
            if m is None:
                raise ValueError(f"fault {k!r} needs a module number: {form}")
            if not _is_int(m):
                raise ValueError(f"fault {k!r}: module must be an integer (1-based), got {m!r}")
            if m < 1:
                raise ValueError(f"fault {k!r}: module {m} must be >= 1 (modules count from 1)")
            object.__setattr__(self, "module", int(m))
        elif m is not None:
            raise ValueError(f"fault {k!r} acts on the whole robot, it takes no module: {form}")
        v = self.value
        if not _HAS_VALUE[k]:
            if v is not None:
                raise ValueError(f"fault {k!r} takes no value: {form}")
            return
        if v is None:
            raise ValueError(f"fault {k!r} needs a value: {form}")
        if k == "stuck":
            if isinstance(v, float | np.floating) and math.isfinite(v) and float(v).is_integer():
                v = int(v)
            if not _is_int(v):
                raise ValueError(f"fault 'stuck': the level must be an integer, got {v!r}")
            if v < 0:
                raise ValueError(f"fault 'stuck': level {v} must be >= 0")
            object.__setattr__(self, "value", int(v))
            return
        if isinstance(v, bool | np.bool_) or not isinstance(v, int | float | np.number):
            raise ValueError(f"fault {k!r}: the factor must be a number, got {v!r}")
        v = float(v)
        if not math.isfinite(v):
            raise ValueError(f"fault {k!r}: the factor {v!r} is not a finite number")
        if k == "amplitude" and not 0.0 < v <= 1.0:
            raise ValueError(f"fault 'amplitude': the factor {v!r} must be in (0, 1]")
        if k == "friction" and not 0.0 < v <= MAX_FRICTION_FACTOR:
            raise ValueError(
                f"fault 'friction': the factor {v!r} must be positive and at most "
                f"{MAX_FRICTION_FACTOR:g}"
            )
        object.__setattr__(self, "value", v)

    # --- text form -------------------------------------------------------------------
    @classmethod
    def parse(cls, text: str | Fault) -> Fault:
        """A fault from its string form, e.g. ``"reverse:4"``, ``"friction:0.3"``."""
        if isinstance(text, Fault):
            return text
        if not isinstance(text, str):
            raise ValueError(f"a fault is a string like 'reverse:4', got {text!r}")
        parts = [p.strip() for p in text.strip().split(":")]
        kind = parts[0].lower()
        if kind not in KINDS:
            raise ValueError(
                f"fault {text!r}: unknown kind {parts[0]!r}, use one of "
                + ", ".join(_FORMS.values())
            )
        n_args = int(_HAS_MODULE[kind]) + int(_HAS_VALUE[kind])
        if len(parts) != 1 + n_args:
            raise ValueError(f"fault {text!r}: expected the form {_FORMS[kind]}")
        args = parts[1:]
        module = None
        if _HAS_MODULE[kind]:
            try:
                module = int(args.pop(0))
            except ValueError:
                raise ValueError(
                    f"fault {text!r}: the module must be an integer (1-based): {_FORMS[kind]}"
                ) from None
        value = None
        if _HAS_VALUE[kind]:
            raw = args.pop(0)
            try:
                value = int(raw) if kind == "stuck" else float(raw)
            except ValueError:
                what = "level must be an integer" if kind == "stuck" else "factor must be a number"
                raise ValueError(f"fault {text!r}: the {what}: {_FORMS[kind]}") from None
        return cls(kind, module, value)

    def __str__(self) -> str:
        parts = [self.kind]
        if self.module is not None:
            parts.append(str(self.module))
        if self.value is not None:
            text = repr(self.value)  # the shortest form that parses back to the same float
            parts.append(text[:-2] if text.endswith(".0") else text)
        return ":".join(parts)

    # --- fit to a robot --------------------------------------------------------------
    def check(self, spec: RobotSpec) -> Fault:
        """Raise a ValueError if this fault does not fit the robot `spec`; else return it."""
        if self.module is not None and not 1 <= self.module <= spec.n_modules:
            raise ValueError(
                f"fault {str(self)!r}: module {self.module} is out of range, the robot "
                f"{spec.pattern!r} has modules 1..{spec.n_modules}"
            )
        if self.kind == "stuck" and not 0 <= self.value < spec.n_levels:
            raise ValueError(
                f"fault {str(self)!r}: level {self.value} is out of range, the robot has "
                f"levels 0..{spec.n_levels - 1}"
            )
        return self

    def describe(self, spec: RobotSpec | None = None) -> str:
        """A readable sentence, e.g. ``'module 4 (L): motor reversed'``."""
        if self.kind == "friction":
            return f"ground friction of the feet x {self.value:g}"
        where = f"module {self.module}"
        if spec is not None and self.module <= spec.n_modules:
            where += f" ({spec.pattern[self.module - 1]})"
        if self.kind == "reverse":
            return f"{where}: motor reversed"
        if self.kind == "amplitude":
            return f"{where}: amplitude x {self.value:g}"
        level = str(self.value)
        if spec is not None and self.module <= spec.n_modules and self.value < spec.n_levels:
            level = spec.level_names(spec.pattern[self.module - 1])[self.value]
        return f"{where}: stuck at level {level}"


FaultsLike = str | Fault | Iterable[str | Fault] | None


def parse_faults(faults: FaultsLike) -> tuple[Fault, ...]:
    """Faults from None, one fault (string or `Fault`), a comma-separated string (``""``:
    none; an empty item beside a fault, as in ``"reverse:4,"``, is refused), or a list."""
    if faults is None:
        return ()
    if isinstance(faults, Fault):
        return (faults,)
    if isinstance(faults, str):
        items = faults.split(",")
        empty = [p for p in items if not p.strip()]
        if empty and len(empty) < len(items):
            raise ValueError(f"faults {faults!r} has an empty item: remove the extra comma")
        return tuple(Fault.parse(p) for p in items if p.strip())
    try:
        items = list(faults)
    except TypeError:
        raise ValueError(
            f"faults must be strings like 'reverse:4' or Faults, got {faults!r}"
        ) from None
    return tuple(Fault.parse(f) for f in items)


def check_faults(faults: FaultsLike, spec: RobotSpec) -> tuple[Fault, ...]:
    """Parse `faults` and check them against `spec` (also: no kind twice on one module)."""
    out = parse_faults(faults)
    seen: dict[tuple[str, int | None], Fault] = {}
    for f in out:
        f.check(spec)
        key = (f.kind, f.module)
        if key in seen:
            where = "the robot" if f.module is None else f"module {f.module}"
            raise ValueError(
                f"faults {str(seen[key])!r} and {str(f)!r}: two {f.kind!r} faults on {where}"
            )
        seen[key] = f
    return out


def fault_table(spec: RobotSpec, faults: FaultsLike) -> np.ndarray:
    """The level→angle table the motors follow, shape (n_modules, n_levels), under `faults`.

    Without faults it is `RobotSpec.level_angle_table` (the same floats).
    """
    table = spec.level_angle_table()
    for f in check_faults(faults, spec):
        if f.module is None:
            continue
        j = f.module - 1
        row = table[j]
        if f.kind == "reverse":
            table[j] = row[::-1].copy()
        elif f.kind == "amplitude":
            mid = 0.5 * (row[0] + row[-1])
            table[j] = mid + f.value * (row - mid)
        elif f.kind == "stuck":
            table[j] = row[f.value]
    return table


def friction_factor(faults: FaultsLike) -> float:
    """The factor on the feet's ground friction under `faults` (1.0 without a friction fault)."""
    factor = 1.0
    for f in parse_faults(faults):
        if f.kind == "friction":
            factor *= f.value
    return factor
