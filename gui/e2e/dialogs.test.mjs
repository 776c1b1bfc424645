// End-to-end: a state's dialog (the generic dialog libraries, examples/ask_the_operator) asked in the GUI
// as a modal and answered from it; a stop withdraws it.
import assert from 'node:assert/strict';
import { cpSync, mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { after, before, test } from 'node:test';
import { GUI, launchBrowser, openGui, startServer, storeEval, waitFor } from './harness.mjs';

let browser;
before(async () => {
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
});

async function session() {
  const dir = join(mkdtempSync(join(tmpdir(), 'rafcon-e2e-')), 'ask_the_operator');
  cpSync(join(GUI, '..', 'examples', 'ask_the_operator'), dir, { recursive: true });
  const srv = await startServer([dir]);
  const gui = await openGui(browser, srv.url);
  await waitFor(() => storeEval(gui.page, (s) => !!s.machine), { what: 'the machine' });
  return { srv, ...gui, close: async () => (await gui.context.close(), await srv.stop()) };
}

const lastOutcome = (page) => storeEval(page, (s) => s.machine.runs.at(-1)?.outcome?.name ?? null);

test('a dialog of a running state is shown as a modal and the chosen option decides the outcome', async () => {
  const s = await session();
  const { page } = s;
  try {
    await page.click('[data-testid=exec-start]');
    await page.waitForSelector('[data-testid=operator-dialog]', { timeout: 15000 });
    const text = await page.textContent('[data-testid=operator-dialog]');
    assert.match(text, /Go on\?/);
    assert.match(text, /The robot waits for your decision/);
    assert.match(text, /asked by Go on\? \[ASKOPR\/ASKDLG\]/);
    const options = await page.$$eval('[data-testid=od-option]', (l) => l.map((b) => b.textContent));
    assert.deepEqual(options, ['go on', 'stop']);
    await page.click('[data-testid=od-option] >> text=go on');
    await page.waitForSelector('[data-testid=operator-dialog]', { state: 'detached', timeout: 10000 });
    await waitFor(async () => (await lastOutcome(page)) !== null, { timeout: 20000, what: 'the end of the run' });
    assert.equal(await lastOutcome(page), 'went on');

    // closed without a button: Dialog [2 options] ends aborted, which the machine leads to `stopped`
    await page.click('[data-testid=exec-start]');
    await page.waitForSelector('[data-testid=operator-dialog]', { timeout: 15000 });
    await page.click('[data-testid=od-close]');
    await waitFor(async () => (await storeEval(page, (x) => x.machine.runs.length)) === 2 && (await lastOutcome(page)) !== null, {
      timeout: 20000,
      what: 'the end of the second run',
    });
    assert.equal(await lastOutcome(page), 'stopped');
  } finally {
    await s.close();
  }
});

test('a client that connects while a dialog is open sees it; a stop withdraws it everywhere', async () => {
  const s = await session();
  try {
    await s.page.click('[data-testid=exec-start]');
    await s.page.waitForSelector('[data-testid=operator-dialog]', { timeout: 15000 });
    const second = await openGui(browser, s.srv.url);
    try {
      await second.page.waitForSelector('[data-testid=operator-dialog]', { timeout: 10000 });
      await s.page.evaluate(() => window.__rafcon.store.send('stop', { machine_id: window.__rafcon.store.machine.id }));
      for (const page of [s.page, second.page]) {
        await page.waitForSelector('[data-testid=operator-dialog]', { state: 'detached', timeout: 10000 });
      }
      await waitFor(async () => (await lastOutcome(s.page)) === 'preempted', { timeout: 20000, what: 'the preempted end' });
    } finally {
      await second.context.close();
    }
  } finally {
    await s.close();
  }
});
