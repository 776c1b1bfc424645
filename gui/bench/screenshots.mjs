// Takes the README screenshots of the editor (gui/screenshots/*.png) against the mock or the real server.
import { mkdirSync } from 'node:fs';
import { join } from 'node:path';
import { GUI, fixtureFolder, launchBrowser, openGui, startServer } from '../e2e/harness.mjs';

const out = join(GUI, 'screenshots');
mkdirSync(out, { recursive: true });
const which = process.argv[2] ?? 'counter';
const machine = which.includes('/') ? which : fixtureFolder(which);
const srv = await startServer([machine]);
const browser = await launchBrowser();
try {
  const { page, errors } = await openGui(browser, srv.url);
  await page.waitForFunction(() => window.__rafcon.store.machine && !window.__rafcon.store.machine.autoWins, null, { timeout: 120000 }).catch(() => {});
  await page.waitForTimeout(800);
  const file = join(out, `${process.argv[3] ?? which.split('/').pop()}.png`);
  await page.screenshot({ path: file });
  console.log('wrote', file, errors.length ? `page errors: ${errors.join('; ')}` : '');
} finally {
  await browser.close();
  await srv.stop();
}
