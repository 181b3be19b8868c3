// The viewer's tests run in Debian's Chromium (never a downloaded browser), with the flags of
// DEVELOPERS.md; screenshots and traces go to out/test-artifacts/viewer/.
import { defineConfig } from '@playwright/test';

export const CHROMIUM_FLAGS = [
  '--headless',
  '--no-sandbox',
  '--disable-gpu',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
  // WebGL without a GPU: Chromium's software rasteriser (SwiftShader), which it no longer
  // falls back to unasked.
  '--enable-unsafe-swiftshader',
];

export default defineConfig({
  testDir: 'tests',
  timeout: 180_000,
  expect: { timeout: 30_000 },
  workers: 1,
  reporter: [['list']],
  outputDir: '../out/test-artifacts/viewer/results',
  use: {
    headless: true,
    viewport: { width: 1280, height: 800 },
    launchOptions: { executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium', args: CHROMIUM_FLAGS },
  },
});
