// Launch Debian's chromium through playwright-core (no browser download).
import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';

export const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';

/** `options`: more of playwright's context options (e.g. a phone: viewport, hasTouch, isMobile). */
export async function launch(options = {}) {
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'heatplan-chromium-'));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1280, height: 900 },
    deviceScaleFactor: Number(process.env.DPR || 1),
    args: [
      '--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--disable-background-timer-throttling', '--disable-renderer-backgrounding',
    ],
    ...options,
  });
  const close = async () => {
    await context.close();
    fs.rmSync(userDataDir, { recursive: true, force: true });
  };
  return { context, close };
}

/** The page's uncaught errors and console errors (but a missing favicon), collected as they come. */
export function pageErrors(page) {
  const errors = [];
  page.on('pageerror', (e) => errors.push(e.message));
  page.on('console', (m) => {
    if (m.type() === 'error' && !/favicon/.test(m.text())) errors.push(m.text());
  });
  return errors;
}

/**
 * The named checks of one test file: `check(name, fn)` runs `fn`, logs `ok` or `FAIL` with the
 * error and counts the failures; `finish()` logs the summary and exits 1 if any check failed.
 */
export function checks(tag) {
  const log = (...a) => console.log(`[${tag}]`, ...a);
  let failures = 0;
  const check = async (name, fn) => {
    try {
      await fn();
      log(`ok   ${name}`);
    } catch (e) {
      failures++;
      log(`FAIL ${name}\n${e.stack || e}`);
    }
  };
  const finish = () => {
    if (failures) {
      log(`${failures} check(s) failed`);
      process.exit(1);
    }
    log('all checks passed');
  };
  return { log, check, finish };
}
