"""Every bundled scenario's trial report, rendered in Chromium: the page draws (a screenshot
with real content, saved under out/test-artifacts/reports/), and the figures it shows equal the
trial's summary.json and its row in the work-situation database (all three read here, the
database through Python's own sqlite3)."""

import html.parser
import json
import pathlib
import shutil
import sqlite3
import subprocess

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
ARTIFACTS = REPO / "out" / "test-artifacts" / "reports"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
SCENARIOS = sorted(p for p in (REPO / "scenarios").glob("*.toml") if "[[programme]]" in p.read_text())


class Figures(html.parser.HTMLParser):
    """The text of every element with an id, from Chromium's rendered DOM."""

    def __init__(self) -> None:
        super().__init__()
        self.by_id: dict[str, str] = {}
        self._open: list[str | None] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag in ("br", "meta", "line", "rect", "circle", "polyline"):
            return
        ident = dict(attrs).get("id")
        self._open.append(ident)
        if ident:
            self.by_id[ident] = ""

    def handle_endtag(self, tag: str) -> None:
        if tag in ("br", "meta", "line", "rect", "circle", "polyline"):
            return
        if self._open:
            self._open.pop()

    def handle_data(self, data: str) -> None:
        for ident in self._open:
            if ident:
                self.by_id[ident] += data


def render(page: pathlib.Path, png: pathlib.Path) -> str:
    """Chromium's DOM of the page after rendering, and its screenshot at `png`."""
    assert pathlib.Path(CHROMIUM).exists(), "Debian chromium is missing: scripts/test.sh installs it"
    url = page.resolve().as_uri()
    shot = subprocess.run([CHROMIUM, *CHROMIUM_FLAGS, "--window-size=1300,2200", f"--screenshot={png}", url], capture_output=True, timeout=120)
    assert shot.returncode == 0 and png.exists(), shot.stderr.decode()[-2000:]
    dom = subprocess.run([CHROMIUM, *CHROMIUM_FLAGS, "--dump-dom", url], capture_output=True, timeout=120)
    assert dom.returncode == 0, dom.stderr.decode()[-2000:]
    return dom.stdout.decode()


def png_pixels(png: pathlib.Path) -> np.ndarray:
    """The screenshot as an RGB array."""
    from PIL import Image

    with Image.open(png) as im:
        return np.asarray(im.convert("RGB"), dtype=np.int32)


@pytest.mark.parametrize("scenario", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_report_renders_and_agrees_with_summary_and_database(scenario: pathlib.Path, prehensa_bin: pathlib.Path, tmp_path: pathlib.Path) -> None:
    db = tmp_path / "situations.db"
    out = tmp_path / "trial"
    run = subprocess.run([str(prehensa_bin), "run", str(scenario), "--db", str(db), "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=1800)
    assert run.returncode == 0, run.stderr[-3000:]
    summary = json.loads((out / "summary.json").read_text())
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    png = ARTIFACTS / f"{scenario.stem}.png"
    dom = render(out / "report.html", png)
    figures = Figures()
    figures.feed(dom)
    shown = {k: v.strip() for k, v in figures.by_id.items()}

    # The page drew: mostly white paper, but with many distinct colours (text, plots, bands).
    pixels = png_pixels(png)
    assert pixels.shape[0] >= 2000 and pixels.shape[1] >= 1200
    assert pixels.std() > 20
    colours = np.unique(pixels[::4, ::4].reshape(-1, 3), axis=0)
    assert len(colours) > 200, f"{len(colours)} colours"

    with sqlite3.connect(db) as conn:
        conn.row_factory = sqlite3.Row
        (row,) = conn.execute("SELECT * FROM trials").fetchall()
        assert conn.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        samples = conn.execute("SELECT count(*) FROM trial_timeline WHERE trial_id = ?", (row["id"],)).fetchone()[0]
        ram_forces = [(r[0], r[1]) for r in conn.execute("SELECT t, ram_force_n FROM trial_timeline WHERE trial_id = ?", (row["id"],))]

    risk = summary["risk"]
    assert shown["trial-id"] == str(row["id"]) == str(summary["trial_id"])
    assert shown["verdict"] == row["verdict"] == summary["verdict"]
    assert shown["injuries"] == str(row["injuries"]) == str(summary["injuries"])
    assert shown["hazardous-events"] == str(row["hazardous_events"]) == str(summary["hazardous_events"])
    assert shown["trips"] == str(row["trips"]) == str(len(summary["trips"]))
    # What broke each trip's beam (a finger, a palm, a forearm or the sheet).
    for k, trip in enumerate(summary["trips"]):
        assert shown[f"trip-by-{k + 1}"] == trip["by"]
    # Each strike of the sheet on a hand, with the force it pressed it with.
    for k, strike in enumerate(summary["strikes"]):
        assert shown[f"strike-force-{k + 1}"] == f"{strike['force_n']:.1f}"
        assert strike["over_limit"] == (strike["force_n"] > strike["transient_limit_n"])
    assert shown["peak-r"] == f"{row['peak_r']:.1f}" == f"{risk['peak_r']:.1f}"
    assert shown["peak-r-band"] == row["peak_r_band"] == risk["peak_r_band"]
    assert shown["mean-r"] == f"{risk['mean_r']:.1f}"
    assert shown["entries"] == str(risk["exposure"]["entries"])
    assert shown["dwell-s"] == f"{risk['exposure']['dwell_s']:.2f}"
    assert shown["closest-fingertip-mm"] == f"{summary['smallest_fingertip_distance_mm']['overall']:.1f}"
    assert shown["bends-completed"] == f"{summary['bends_completed']} of {summary['bends_programmed']}"
    # The Computation section: the step's tail and the solve's unconverged steps.
    assert shown["step-p999-us"] == f"{summary['step_time_us']['p999']:.0f}"
    assert shown["unconverged-steps"] == str(summary["solver"]["unconverged_steps"])
    # The ram's force: recorded in every stored sample, each bend's largest in the bends table,
    # and no sample of a made bend's stroke above it (the 10 ms samples may miss a short peak);
    # a stroke that met nothing (a careless operator's part dropped off the die) records none.
    assert all(f is not None and f >= 0.0 for _, f in ram_forces)
    for k, bend in enumerate(summary["bends"]):
        if bend["largest_ram_force_kn"] is None:
            continue
        assert shown[f"ram-force-bend-{k + 1}"] == f"{bend['largest_ram_force_kn']:.1f}"
        if bend["finished_s"] is not None:
            stroke = [f for t, f in ram_forces if bend["started_s"] <= t <= bend["finished_s"]]
            assert stroke and max(stroke) / 1e3 <= bend["largest_ram_force_kn"] + 1e-9
            assert (max(stroke) > 0.0) == (bend["largest_ram_force_kn"] > 0.0), bend
    # Both angles of each bend in the table; a bend made to its angle opened from under load by
    # the springback the control corrected for.
    for k, bend in enumerate(summary["bends"]):
        if bend["angle_under_load_deg"] is None:
            continue
        assert shown[f"loaded-angle-bend-{k + 1}"] == f"{bend['angle_under_load_deg']:.2f}"
        assert shown[f"springback-bend-{k + 1}"] == f"{bend['springback_deg']:.2f}"
        pressed = bend["punch_first_pressed"]
        assert shown.get(f"first-pressed-bend-{k + 1}") == (pressed["what"] if pressed else None)
        assert shown[f"line-shift-bend-{k + 1}"] == f"{bend['bend_line_shift_mm']:+.2f}"
        if bend["finished_s"] is not None and abs(bend["angle_error_deg"]) < 0.5:
            assert bend["angle_correction"]
            assert abs(bend["springback_deg"] - bend["expected_springback_deg"]) < 0.1 * bend["expected_springback_deg"], bend
    assert json.loads(row["summary"]) == summary
    assert row["seed"] == summary["seed"] and row["scenario"] == summary["scenario"]
    # The timeline stored whole: one sample per 10 ms of simulated time.
    assert abs(samples - summary["simulated_s"] * 100) <= 2
