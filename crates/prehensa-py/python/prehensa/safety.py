"""Safety distances of the standards (SI units: metres, seconds).

Mirrors ``prehensa_press::standards`` (rules and sources in docs/safety-standards.md):
:func:`iso13855` gives a protective device's minimum distance ``S = K T + C`` (and a laser
AOPD's least beam distance below the punch tip), :func:`iso13857` the safety distance for
reaching through an opening (Table 4, persons 14 years and older). Each returns a dict.
"""

from __future__ import annotations

from typing import Literal, Optional

from prehensa import _native

Device = Literal["light-curtain", "multi-beam", "single-beam", "two-hand", "laser-aopd"]


def iso13855(device: Device, response: float, resolution: Optional[float] = None, beams: int = 4,
             approach: Literal["normal", "parallel"] = "normal", height: Optional[float] = None,
             closing_speed: float = 0.2) -> dict[str, object]:
    """ISO 13855 minimum distance (m) from ``device``'s detection zone to the hazard.

    ``response`` is T (s): the device's response plus the machine's stopping time;
    ``resolution`` a light curtain's detection capability d (m); ``beams`` a multi-beam
    device's count (2–4); ``height`` (m) a parallel approach's zone height; ``closing_speed``
    (m/s) the ram's for a laser AOPD. Returns ``distance`` (m), ``k`` (m/s), ``c`` (m), ``rule``
    and ``steps``. Raises ``ValueError`` naming the bad input."""
    distance, k, c, rule, steps = _native._iso13855(device, float(response), resolution, int(beams), approach, height,
                                                     float(closing_speed))
    return {"distance": distance, "k": k, "c": c, "rule": rule, "steps": steps}


def iso13857(opening: Literal["slot", "square", "round"], size: float, slot_length: Optional[float] = None) -> dict[str, object]:
    """ISO 13857 Table 4 safety distance (m) for reaching through an ``opening`` of ``size`` (m:
    a slot's width, a square's side, a round hole's diameter; at most 0.12 m); ``slot_length``
    (m) applies the thumb note for 20–30 mm slots. Returns ``distance``, ``body_part``, ``row``."""
    distance, body_part, row = _native._iso13857(opening, float(size), slot_length)
    return {"distance": distance, "body_part": body_part, "row": row}
