import { chromium } from 'playwright-core';
const [url, out, click] = process.argv.slice(2);
const b = await chromium.launch({ executablePath: '/usr/bin/chromium', headless: true, args: ['--no-sandbox', '--disable-gpu'] });
const p = await (await b.newContext({ viewport: { width: 1400, height: 900 } })).newPage();
await p.goto(url);
await p.waitForSelector('[data-testid=link].link-connected', { timeout: 15000 });
await p.waitForTimeout(1000);
if (process.argv[5]) { await p.click(process.argv[5]); await p.waitForTimeout(800); }
if (click) { await p.click(`[data-testid=tree-row][data-path="${click}"]`); await p.waitForTimeout(500); }
await p.screenshot({ path: out });
await b.close();
