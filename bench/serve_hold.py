"""Lateness of `prehensa serve` while the browser's keyboard hands hold the part.

Starts `prehensa serve SCENARIO` on a free local port, connects as a viewer, switches the
hands to the browser driver (the trial restarts; with no key pressed the hands keep their
starting posture, grip 1/2, holding the part), acknowledges every frame as a page would, and
reads `/api/stats` (docs/viewer.md) twice: `--settle` seconds after the switch and at the end.
It prints, for the whole trial and for the part after the settling, the steps, those finished
more than 5 ms after their due time and the worst lateness (the histogram's bin).

    .venv/bin/python bench/serve_hold.py [--bin target/release/prehensa] [--seconds 10]
        [--settle 2] [--json] SCENARIO...
"""

from __future__ import annotations

import argparse
import asyncio
import json
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import websockets


def free_port() -> int:
    """A local TCP port nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def stats(port: int) -> dict:
    """The physics thread's statistics (`/api/stats`)."""
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/api/stats", timeout=5) as r:
        return json.load(r)


def worst_bin_ms(before: dict, after: dict) -> float:
    """The upper edge of the highest lateness bin that gained steps between two snapshots, ms."""
    gained = [b - a for a, b in zip(before["lateness_histogram"], after["lateness_histogram"])]
    edges = after["lateness_bin_upper_ms"]
    return max((edge for edge, n in zip(edges, gained) if n > 0), default=0.0)


async def hold(port: int, seconds: float, settle: float) -> tuple[dict, dict]:
    """Drives the hands from the browser for `seconds`; the stats after `settle` and at the end."""
    async with websockets.connect(f"ws://127.0.0.1:{port}/ws", max_size=None) as ws:
        await ws.send(json.dumps({"type": "drive", "by": "browser"}))
        start = time.monotonic()
        settled = None
        while time.monotonic() - start < seconds:
            if settled is None and time.monotonic() - start >= settle:
                settled = stats(port)
            try:
                message = await asyncio.wait_for(ws.recv(), 0.25)
            except asyncio.TimeoutError:
                continue
            if isinstance(message, str):
                frame = json.loads(message)
                if "seq" in frame:
                    await ws.send(json.dumps({"type": "ack", "seq": frame["seq"]}))
        return settled if settled is not None else stats(port), stats(port)


def measure(binary: str, scenario: str, seconds: float, settle: float) -> dict:
    """One scenario: serve it, hold, and summarise."""
    port = free_port()
    with tempfile.TemporaryDirectory() as tmp:
        server = subprocess.Popen(
            [binary, "serve", scenario, "--port", str(port), "--db", str(Path(tmp) / "situations.db")],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        try:
            for _ in range(150):
                try:
                    stats(port)
                    break
                except OSError:
                    time.sleep(0.2)
            else:
                raise SystemExit(f"{scenario}: prehensa serve did not answer on port {port}")
            settled, end = asyncio.run(hold(port, seconds, settle))
        finally:
            server.terminate()
            server.wait()
    return {
        "scenario": scenario,
        "steps": end["steps"],
        "late": end["late"],
        "worst_lateness_ms": end["lateness_ms"]["max"],
        "after_settling": {
            "settle_s": settle,
            "steps": end["steps"] - settled["steps"],
            "late": end["late"] - settled["late"],
            "worst_lateness_bin_ms": worst_bin_ms(settled, end),
        },
        "busy_share": end["busy_share"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenarios", nargs="+", help="scenario files (TOML)")
    parser.add_argument("--bin", default="target/release/prehensa", help="the prehensa binary")
    parser.add_argument("--seconds", type=float, default=10.0, help="how long the hands hold, s")
    parser.add_argument("--settle", type=float, default=2.0, help="the start left out of the second count, s")
    parser.add_argument("--json", action="store_true", help="JSON instead of a table")
    args = parser.parse_args()
    if not 0.0 <= args.settle < args.seconds:
        sys.exit(f"--settle: expected 0 <= settle < seconds ({args.seconds}), got {args.settle}")
    results = [measure(args.bin, s, args.seconds, args.settle) for s in args.scenarios]
    if args.json:
        print(json.dumps({"runs": results}, indent=1))
        return
    print(f"{'scenario':40s} {'steps':>6s} {'late':>5s} {'worst ms':>9s} | after {args.settle:g} s: {'steps':>6s} {'late':>5s} {'worst bin ms':>12s}")
    for r in results:
        a = r["after_settling"]
        print(f"{r['scenario']:40s} {r['steps']:6d} {r['late']:5d} {r['worst_lateness_ms']:9.2f} |          {a['steps']:6d} {a['late']:5d} {a['worst_lateness_bin_ms']:12.1f}")


if __name__ == "__main__":
    main()
