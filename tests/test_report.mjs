#!/usr/bin/env node
// The review page in a real browser: Debian's chromium, headless, driven by playwright-core.
// Animates examples/speech.wav with --report and --tags-out, opens the page from file:// with every
// network request refused, and checks that it loads without console errors or page errors, that
// the drawing has one .vowel-mark per vowel of the tags JSON, and that the hover cursor script runs.
//   node tests/test_report.mjs PROMANIM_EXE SOURCE_DIR
// Exit status: 0 pass, 1 fail, 77 skipped (chromium or node_modules/playwright-core missing; CTest
// SKIP_RETURN_CODE).
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { Checks, browserTools, launchChromium, scriptArgs } from './browser_support.mjs';

const [exe, sourceDir] = scriptArgs('test_report.mjs', ['PROMANIM_EXE', 'SOURCE_DIR']);
const { playwright } = browserTools(sourceDir, [],
  'node_modules/playwright-core');

const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'promanim-report-'));
const checks = new Checks();
const check = checks.check;

let browser;
try {
  const html = path.join(dir, 'speech.report.html');
  const tagsPath = path.join(dir, 'speech.tags.json');
  execFileSync(exe, [path.join(sourceDir, 'examples/speech.wav'), '--rig', path.join(sourceDir, 'rigs/pim.glb'),
    '--profile', path.join(sourceDir, 'profiles/pim.json'), '-o', path.join(dir, 'speech.glb'), '--tags-out', tagsPath,
    '--report', html, '--quiet'], { stdio: 'inherit' });
  const tags = JSON.parse(fs.readFileSync(tagsPath, 'utf8'));

  browser = await launchChromium(playwright);
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  const problems = [];
  const requests = [];
  page.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') problems.push(m.type() + ': ' + m.text()); });
  page.on('pageerror', (e) => problems.push('page error: ' + e.message));
  // Self-contained: anything but the page itself is a failure (and is not fetched).
  await page.route('**/*', (route) => {
    const url = route.request().url();
    if (url === 'file://' + html) return route.continue();
    requests.push(url);
    return route.abort();
  });
  await page.goto('file://' + html, { waitUntil: 'load' });

  const marks = await page.locator('.vowel-mark').count();
  check(tags.vowels.length > 0, `the example has vowels (${tags.vowels.length})`);
  check(marks === tags.vowels.length, `.vowel-mark count ${marks} equals the tags' vowel count ${tags.vowels.length}`);
  const levels = await page.$$eval('.vowel-mark', (els) => els.map((e) => Number(e.getAttribute('data-level'))));
  const expected = tags.vowels.map((v) => v.prominence ?? v.level);
  check(JSON.stringify(levels) === JSON.stringify(expected), 'each mark carries its vowel\'s prominence level');
  const clips = await page.locator('.clip-mark').count();
  check(clips > 0, `clip marks drawn (${clips})`);
  const lanes = await page.$$eval('g.lane', (els) => els.map((e) => e.getAttribute('data-lane')));
  for (const lane of ['waveform', 'intensity', 'pitch', 'vowels', 'tone units', 'head', 'body', 'arms', 'legs', 'brows',
    'blinks', 'gaze', 'jaw'])
    check(lanes.includes(lane), `lane "${lane}"`);
  const title = await page.locator('.clip-mark title').first().textContent();
  check(/\(head|\(body|\(arms|\(legs/.test(title ?? ''), `clip names on hover: "${title}"`);

  // The script: hovering the drawing moves the cursor and shows the time; a level toggle hides marks.
  const box = await page.locator('#timeline').boundingBox();
  await page.mouse.move(box.x + 400, box.y + 100);
  const readout = await page.locator('#readout').textContent();
  check(/^t = \d+\.\d{3} s$/.test(readout ?? ''), `time readout on hover: "${readout}"`);
  await page.locator('.level-toggle[data-level="0"]').uncheck();
  const hidden = await page.locator('.vowel-mark.hidden').count();
  check(hidden === levels.filter((l) => l === 0).length, `unticking level 0 hides its ${hidden} marks`);

  check(problems.length === 0, 'no console errors or warnings' + (problems.length ? ': ' + problems.join(' | ') : ''));
  check(requests.length === 0, 'no network requests' + (requests.length ? ': ' + requests.join(' ') : ''));
} catch (e) {
  checks.fail(e);
} finally {
  if (browser) await browser.close();
  fs.rmSync(dir, { recursive: true, force: true });
}
checks.exit();
