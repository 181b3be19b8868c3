// Starts `prehensa serve` for a test on a free port, with its own database, and stops it after.
import { spawn, type ChildProcess } from 'node:child_process';
import { mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

export const REPO = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
export const BIN = process.env.PREHENSA_BIN ?? path.join(REPO, 'target/release/prehensa');
export const ARTIFACTS = path.join(REPO, 'out/test-artifacts/viewer');

export interface Server { url: string; process: ChildProcess; db: string; output: () => string; stop: () => Promise<void> }

/** Runs the binary to its end (for storing a trial before a replay). */
export function runToEnd(args: string[]): Promise<string> {
  return new Promise((resolve, reject) => {
    const p = spawn(BIN, args, { cwd: REPO });
    let out = '';
    p.stdout.on('data', (d) => (out += d));
    p.stderr.on('data', (d) => (out += d));
    p.on('exit', (code) => (code === 0 ? resolve(out) : reject(new Error(`${args.join(' ')} exited ${code}:\n${out}`))));
  });
}

export function tempDb(): string {
  return path.join(mkdtempSync(path.join(tmpdir(), 'prehensa-viewer-')), 'situations.db');
}

export function startServer(args: string[], db = tempDb()): Promise<Server> {
  return new Promise((resolve, reject) => {
    const p = spawn(BIN, ['serve', '--port', '0', '--db', db, '--web', path.join(REPO, 'web/dist'), ...args], { cwd: REPO });
    let out = '';
    const timer = setTimeout(() => reject(new Error(`serve did not start:\n${out}`)), 60_000);
    const onData = (d: Buffer) => {
      out += d.toString();
      const m = out.match(/Serving the viewer on (http:\/\/[0-9.:]+)\//);
      if (m) {
        clearTimeout(timer);
        resolve({
          url: m[1],
          process: p,
          db,
          output: () => out,
          stop: () =>
            new Promise((done) => {
              if (p.exitCode !== null) return done();
              p.on('exit', () => done());
              p.kill('SIGINT');
            }),
        });
      }
    };
    p.stdout.on('data', onData);
    p.stderr.on('data', onData);
    p.on('exit', (code) => reject(new Error(`serve exited ${code}:\n${out}`)));
  });
}
