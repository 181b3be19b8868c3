// Soak benchmark of `prehensa serve` (a benchmark, not a test: it reports, it does not assert).
//
//   node web/bench/soak.mjs [--minutes 10] [--baseline-minutes 3] [--viewers 2] [--scenario FILE]
//
// One server runs the scenario over and over (--repeat). First a baseline with no viewer, then
// the soak: each of the viewers connects, reads frames for a few seconds (acknowledging them as
// the page does, or not at all, or stalling — a frozen tab), disconnects (cleanly or by
// dropping the socket) and connects again, for the whole soak. Every 5 s it samples the
// server's resident memory and its physics statistics. The physics' step lateness (how long
// after its due wall time each step finished) is compared between the two phases: the ratio
// says what viewers cost the physics. Writes out/bench/serve-soak.json.
import { spawn } from 'node:child_process';
import { mkdirSync, readFileSync, writeFileSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import WebSocket from 'ws';

const REPO = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const arg = (name, fallback) => {
  const i = process.argv.indexOf(`--${name}`);
  return i > 0 ? process.argv[i + 1] : fallback;
};
const MINUTES = Number(arg('minutes', 10));
const BASELINE = Number(arg('baseline-minutes', 3));
const VIEWERS = Number(arg('viewers', 2));
const SCENARIO = arg('scenario', 'scenarios/careful-single-bend.toml');
const BIN = process.env.PREHENSA_BIN ?? path.join(REPO, 'target/release/prehensa');
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function rssMiB(pid) {
  const status = readFileSync(`/proc/${pid}/status`, 'utf8');
  return Number(status.match(/VmRSS:\s+(\d+)/)[1]) / 1024;
}

function startServer() {
  const db = path.join(mkdtempSync(path.join(tmpdir(), 'prehensa-soak-')), 'situations.db');
  const p = spawn(BIN, ['serve', SCENARIO, '--port', '0', '--repeat', '--db', db, '--web', path.join(REPO, 'web/dist')], { cwd: REPO });
  return new Promise((resolve, reject) => {
    let out = '';
    const onData = (d) => {
      out += d;
      const m = out.match(/Serving the viewer on (http:\/\/[0-9.:]+)\//);
      if (m) resolve({ url: m[1], process: p });
    };
    p.stdout.on('data', onData);
    p.stderr.on('data', onData);
    p.on('exit', (code) => reject(new Error(`serve exited ${code}: ${out}`)));
  });
}

const stats = async (url) => (await fetch(`${url}/api/stats`)).json();

/** Lateness quantiles and counts between two readings of the server's statistics. */
function between(a, b) {
  const bins = b.lateness_histogram.map((n, k) => n - (a.lateness_histogram?.[k] ?? 0));
  const total = bins.reduce((x, y) => x + y, 0);
  const q = (share) => {
    let seen = 0;
    for (let k = 0; k < bins.length; k++) {
      seen += bins[k];
      if (seen >= Math.ceil(share * total)) return b.lateness_bin_upper_ms[k];
    }
    return b.lateness_bin_upper_ms[bins.length - 1];
  };
  return {
    steps: b.steps - a.steps,
    late_beyond_bound: b.late - a.late,
    late_bound_ms: b.late_bound_ms,
    late_share: (b.late - a.late) / Math.max(1, b.steps - a.steps),
    lateness_ms: { p50: q(0.5), p90: q(0.9), p99: q(0.99), p999: q(0.999), max_so_far: b.lateness_ms.max },
    fell_behind_1s: b.fell_behind - a.fell_behind,
    busy_share: (b.busy_s - a.busy_s) / Math.max(1e-9, b.paced_s - a.paced_s),
    trials_finished: b.trials_finished - a.trials_finished,
  };
}

/** One viewer connecting and disconnecting until `until`. */
async function viewer(url, id, until, counts) {
  const wsUrl = url.replace('http', 'ws') + '/ws';
  while (Date.now() < until) {
    const mode = ['acking', 'acking', 'silent', 'stalled'][Math.floor(Math.random() * 4)];
    const stay = 2000 + Math.random() * 6000;
    await new Promise((resolve) => {
      const ws = new WebSocket(wsUrl);
      let lastSeq = 0;
      let opened = 0;
      const done = () => {
        counts.modes[mode].seconds += (Date.now() - opened) / 1000;
        if (Math.random() < 0.5) ws.close();
        else ws.terminate();
        resolve();
      };
      ws.on('open', () => {
        counts.connections++;
        opened = Date.now();
        setTimeout(done, stay);
        // A frozen tab: stops reading its socket for a while (the server must drop its frames).
        if (mode === 'stalled') setTimeout(() => ws._socket?.pause(), 500);
      });
      ws.on('message', (data) => {
        counts.bytes += data.length;
        const m = JSON.parse(data.toString());
        if (m.type === 'frame') {
          counts.frames++;
          counts.modes[mode].frames++;
          if (m.seq <= lastSeq) counts.out_of_order++;
          lastSeq = m.seq;
          if (mode === 'acking') ws.send(JSON.stringify({ type: 'ack', seq: m.seq }));
        } else if (m.type === 'scene') counts.scenes++;
        else if (m.type === 'error') counts.errors++;
      });
      ws.on('error', () => {
        counts.socket_errors++;
        resolve();
      });
    });
    await sleep(200 + Math.random() * 800);
  }
}

const server = await startServer();
const pid = server.process.pid;
console.log(`serve ${SCENARIO} on ${server.url} (pid ${pid}); baseline ${BASELINE} min without viewers, then ${MINUTES} min with ${VIEWERS} viewers coming and going`);
const memory = [];
const sample = async (phase, t0) => {
  const s = await stats(server.url);
  memory.push({ t_s: (Date.now() - t0) / 1000, phase, rss_mib: rssMiB(pid), steps: s.steps, late: s.late });
  return s;
};
const t0 = Date.now();
await sleep(5000); // the first trial built
const beforeBaseline = await sample('baseline', t0);
const baselineEnd = Date.now() + BASELINE * 60_000;
while (Date.now() < baselineEnd) {
  await sleep(5000);
  await sample('baseline', t0);
}
const afterBaseline = await sample('baseline', t0);
const counts = {
  connections: 0, frames: 0, scenes: 0, bytes: 0, errors: 0, socket_errors: 0, out_of_order: 0,
  modes: { acking: { seconds: 0, frames: 0 }, silent: { seconds: 0, frames: 0 }, stalled: { seconds: 0, frames: 0 } },
};
const soakEnd = Date.now() + MINUTES * 60_000;
const viewers = Array.from({ length: VIEWERS }, (_, k) => viewer(server.url, k, soakEnd, counts));
let lastPrint = Date.now();
while (Date.now() < soakEnd) {
  await sleep(5000);
  const s = await sample('viewers', t0);
  if (Date.now() - lastPrint > 60_000) {
    lastPrint = Date.now();
    console.log(`  ${((Date.now() - t0) / 60000).toFixed(1)} min: rss ${memory[memory.length - 1].rss_mib.toFixed(1)} MiB, ${s.steps} steps, ${counts.connections} connections, ${counts.frames} frames`);
  }
}
await Promise.all(viewers);
const afterSoak = await sample('viewers', t0);
server.process.kill('SIGINT');

const soakMemory = memory.filter((m) => m.phase === 'viewers').map((m) => m.rss_mib);
const half = soakMemory.slice(Math.floor(soakMemory.length / 2));
const report = {
  scenario: SCENARIO,
  minutes: { baseline: BASELINE, soak: MINUTES },
  viewers: VIEWERS,
  baseline: between(beforeBaseline, afterBaseline),
  soak: between(afterBaseline, afterSoak),
  connections: counts,
  frames_per_second_per_viewer: counts.frames / (MINUTES * 60) / VIEWERS,
  // While connected, by how the viewer read: acknowledging as the page does, never, or stalled.
  frames_per_connected_second: Object.fromEntries(Object.entries(counts.modes).map(([m, c]) => [m, c.frames / Math.max(1e-9, c.seconds)])),
  memory_mib: {
    start_of_soak: soakMemory[0],
    max: Math.max(...soakMemory),
    end: soakMemory[soakMemory.length - 1],
    second_half_min: Math.min(...half),
    second_half_max: Math.max(...half),
  },
  samples: memory,
};
report.soak_over_baseline = {
  late_share: report.soak.late_share / Math.max(1e-9, report.baseline.late_share),
  lateness_p99: report.soak.lateness_ms.p99 / Math.max(1e-9, report.baseline.lateness_ms.p99),
  busy_share: report.soak.busy_share / Math.max(1e-9, report.baseline.busy_share),
};
mkdirSync(path.join(REPO, 'out/bench'), { recursive: true });
writeFileSync(path.join(REPO, 'out/bench/serve-soak.json'), JSON.stringify(report, null, 2));
const { samples, ...shown } = report;
console.log(JSON.stringify(shown, null, 2));
console.log(`(${samples.length} samples) written to out/bench/serve-soak.json`);
