"""prehensa.safety against the standards' own numbers and a manufacturer's worked example."""

import pytest

from prehensa import safety


def test_iso13855_light_curtain_worked_example() -> None:
    # SICK miniTwin4 operating instructions (8012624, 2018): stopping time 290 ms, response
    # 30 ms, 14 mm resolution: 640 mm at 2000 mm/s, over 500 mm, so 1600 mm/s: 512 mm.
    s = safety.iso13855("light-curtain", 0.32, resolution=0.014)
    assert s["distance"] == pytest.approx(0.512) and s["k"] == pytest.approx(1.6) and s["c"] == 0.0
    assert any("recomputed" in step for step in s["steps"])


def test_iso13855_other_devices() -> None:
    # 1600 mm/s × 0.25 s + C: C = 850 (beams), 1200 (single beam), 250 (two-hand).
    assert safety.iso13855("multi-beam", 0.25, beams=3)["distance"] == pytest.approx(1.25)
    assert safety.iso13855("single-beam", 0.25)["distance"] == pytest.approx(1.6)
    assert safety.iso13855("two-hand", 0.25)["distance"] == pytest.approx(0.65)
    # Parallel approach at 500 mm: C = 1200 − 0.4 × 500 = 1000 mm.
    assert safety.iso13855("light-curtain", 0.2, resolution=0.03, approach="parallel", height=0.5)["distance"] == pytest.approx(1.32)
    # A laser AOPD: 200 mm/s × 60 ms = 12 mm below the punch tip.
    assert safety.iso13855("laser-aopd", 0.06, closing_speed=0.2)["distance"] == pytest.approx(0.012)
    with pytest.raises(ValueError, match="resolution"):
        safety.iso13855("light-curtain", 0.2)
    with pytest.raises(ValueError, match="device"):
        safety.iso13855("fence", 0.2)  # type: ignore[arg-type]


def test_iso13857_table_4() -> None:
    # Rows of Table 4 (persons 14 years and older): a 10 mm slot 80 mm, square 25 mm, round 20 mm.
    assert safety.iso13857("slot", 0.010)["distance"] == pytest.approx(0.080)
    assert safety.iso13857("square", 0.010)["distance"] == pytest.approx(0.025)
    assert safety.iso13857("round", 0.010)["distance"] == pytest.approx(0.020)
    hand = safety.iso13857("slot", 0.025, slot_length=0.06)
    assert hand["distance"] == pytest.approx(0.2) and hand["body_part"] == "hand"
    with pytest.raises(ValueError, match="120 mm"):
        safety.iso13857("round", 0.2)
