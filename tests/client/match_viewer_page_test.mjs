// The match viewer as a user opens it: `gallop rank --html-out DIR` on small synthetic
// quadrupeds, then DIR/index.html from file:// in Debian's headless Chromium (software GL),
// driven by playwright-core. Checks: no console errors, one panel per animation with its rank,
// score and matched ranges, every canvas drew a mesh, and the timeline drives the matches.
//
// Environment: GALLOP_CLI_BINARY (the gallop binary), GALLOP_VIEWER_NODE_MODULES (node_modules
// holding playwright-core), optional GALLOP_CHROMIUM (default /usr/bin/chromium) and
// GALLOP_VIEWER_SCREENSHOT (a PNG path to save the page to). Exits 77 (skipped) without Chromium.
import assert from 'node:assert/strict';
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { createRequire } from 'node:module';
import { tmpdir } from 'node:os';
import { basename, join } from 'node:path';
import test from 'node:test';
import { pathToFileURL } from 'node:url';

const chromium = process.env.GALLOP_CHROMIUM || '/usr/bin/chromium';
if (!existsSync(chromium)) {
  console.log(`SKIPPED: no Chromium at ${chromium} (deploy/install-deps.sh installs it)`);
  process.exit(77);
}
const gallop = process.env.GALLOP_CLI_BINARY;
const require = createRequire(join(process.env.GALLOP_VIEWER_NODE_MODULES, 'playwright-core'));
const { chromium: playwright } = require('playwright-core');

// Colour the page clears every canvas to (match_viewer.js BACKGROUND).
const BACKGROUND = [0x30, 0x34, 0x3a];

test('the rank viewer opens from file:// and shows the query and every match playing', async () => {
  const dir = mkdtempSync(join(tmpdir(), 'gallop-viewer-'));
  const browser = await playwright.launch({
    executablePath: chromium,
    headless: true,
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--disable-background-networking', '--disable-component-update', '--disable-sync',
      '--no-first-run', '--disable-quic'],
  });
  try {
    execFileSync(gallop, ['synth', '--out', dir, '--frames', '16', '--bodies', 'pony',
      '--motions', 'walk,head-nod,trot', '--no-tubes']);
    const query = join(dir, 'pony-walk-syn.obj');
    const view = join(dir, 'view');
    const ranking = JSON.parse(execFileSync(gallop, ['rank', query, dir, '--method', 'graphs',
      '--json', '-q', '--html-out', view], { encoding: 'utf8' }));
    assert.equal(ranking.results.length, 3);

    const page = await browser.newPage({ viewport: { width: 1100, height: 760 } });
    const errors = [];
    page.on('console', (m) => { if (m.type() === 'error') errors.push(m.text()); });
    page.on('pageerror', (e) => errors.push(String(e)));
    // The synthetic animals stand on z = 0 with z up.
    await page.goto(pathToFileURL(join(view, 'index.html')).href + '#up=z');
    await page.waitForSelector('body[data-ready="true"]', { state: 'attached', timeout: 60000 })
      .catch((e) => { throw new Error(`${e.message}\npage errors: ${errors.join('\n')}`); });

    const panels = await page.$$eval('.panel', (els) => els.map((e) => e.innerText));
    assert.equal(panels.length, 1 + ranking.results.length);
    assert.match(panels[0], /Query: .*pony-walk-syn\.obj/);
    ranking.results.forEach((r, i) => {
      const text = panels[i + 1];
      assert.ok(text.includes(`#${i + 1} ${basename(r.path)}`), text);
      assert.ok(text.includes(`rank ${i + 1} \u00b7 score ${Number(r.score).toPrecision(3)}`), text);
      for (const m of r.matched_frames) {
        const range = (x) => (x.first === x.last ? `${x.first}` : `${x.first}\u2013${x.last}`);
        assert.ok(text.includes(`query ${range(m.a)} \u2194 ${range(m.b)}`), text);
      }
    });

    // Every canvas drew something besides the background: the mesh.
    const covered = await page.$$eval('.panel canvas', (canvases, bg) => canvases.map((c) => {
      const copy = document.createElement('canvas');
      copy.width = c.width;
      copy.height = c.height;
      const g = copy.getContext('2d');
      g.drawImage(c, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) {
        if (Math.abs(d[i] - bg[0]) + Math.abs(d[i + 1] - bg[1]) + Math.abs(d[i + 2] - bg[2]) > 24) ++n;
      }
      return n / (c.width * c.height);
    }), BACKGROUND);
    assert.equal(covered.length, panels.length);
    for (const fraction of covered) assert.ok(fraction > 0.01, `canvas coverage ${covered}`);

    // The page plays on its own; moving the slider pauses it and the best match (the query
    // itself) follows frame for frame.
    const before = await page.inputValue('#timeline');
    await page.waitForFunction((v) => document.getElementById('timeline').value !== v, before);
    await page.$eval('#timeline', (t) => {
      t.value = '9';
      t.dispatchEvent(new Event('input'));
    });
    const frameLines = await page.$$eval('.panel .frame', (els) => els.map((e) => e.textContent));
    assert.equal(frameLines[0], 'frame 9');
    assert.equal(frameLines[1], 'frame 9 (matched)');
    assert.equal(await page.textContent('#play'), 'Play');

    if (process.env.GALLOP_VIEWER_SCREENSHOT) {
      await page.screenshot({ path: process.env.GALLOP_VIEWER_SCREENSHOT });
    }
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
    rmSync(dir, { recursive: true, force: true });
  }
});
