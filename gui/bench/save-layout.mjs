// Benchmark helper: opens a machine without layout, lets the GUI lay it out (ELK, written as set_meta edits) and
// saves it with `save_machine_as`, so that the benchmark can also open a big machine whose layout is stored.
// Usage: RAFCON_BIN=… node bench/save-layout.mjs WORKLOAD_DIR OUT_DIR
import { dirname, resolve } from 'node:path';
import { launchBrowser, openGui, startServer } from '../e2e/harness.mjs';

const [src, out] = process.argv.slice(2).map((p) => resolve(p));
if (!src || !out) throw new Error('usage: node bench/save-layout.mjs WORKLOAD_DIR OUT_DIR');
const srv = await startServer([src], { extraArgs: ['--workspace', dirname(out)] });
const browser = await launchBrowser();
try {
  const { page } = await openGui(browser, srv.url);
  await page.waitForFunction(() => window.__rafcon.store.machine && !window.__rafcon.store.machine.autoWins && window.__rafcon.store.machine.dirty, null, { timeout: 300000, polling: 200 });
  const r = await page.evaluate((p) => window.__rafcon.store.send('save_machine_as', { machine_id: window.__rafcon.store.machine.id, path: p }), out);
  console.log('saved with layout:', r.path);
} finally {
  await browser.close();
  await srv.stop();
}
