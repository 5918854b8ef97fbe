"""Names of the switchable simulator effects and the parser for ``--effects`` lists."""

from __future__ import annotations

from collections.abc import Iterable

__all__ = ["EFFECTS", "AERO_EFFECTS", "DIGITAL_EFFECTS", "parse_effects"]

AERO_EFFECTS = ("flapping", "drag", "wind")
"""Physical effects, coefficients from the airframe's ``[aero]`` section (and :class:`sim.Wind`)."""

DIGITAL_EFFECTS = ("noise", "delay", "quantization", "jitter")
"""Non-ideal digital effects for verification, magnitudes in :class:`sim.DigitalEffects`."""

EFFECTS = AERO_EFFECTS + DIGITAL_EFFECTS
"""Every effect name, in the order of the documentation."""


def parse_effects(spec: str | Iterable[str]) -> frozenset[str]:
    """The set of effects named by ``spec``.

    Parameters
    ----------
    spec : str or iterable of str
        ``"all"``, ``"none"`` (or ``""``), a comma-separated list such as
        ``"flapping,drag"``, or an iterable of names.

    Raises
    ------
    ValueError
        If a name is not one of :data:`EFFECTS`; the message names it and lists
        the valid ones.
    """
    if isinstance(spec, str):
        text = spec.strip().lower()
        if text == "all":
            return frozenset(EFFECTS)
        if text in ("", "none"):
            return frozenset()
        names = [n.strip() for n in text.split(",")]
    else:
        names = [str(n).strip().lower() for n in spec]
    unknown = [n for n in names if n not in EFFECTS]
    if unknown:
        raise ValueError(f"unknown effect{'s' if len(unknown) > 1 else ''} "
                         f"{', '.join(repr(n) for n in unknown)}; valid effects: "
                         f"{', '.join(EFFECTS)} (or 'all' / 'none')")
    return frozenset(names)
