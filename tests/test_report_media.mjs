#!/usr/bin/env node
// The watchable review page (--report --report-media) in Debian's chromium, headless, driven by
// playwright-core. Animates examples/speech.wav on the bundled rig and opens the page from file://
// with every request other than the page itself, data: and blob: refused and counted. Checks:
//   - the page embeds the output byte for byte and an Ogg Vorbis stream; the audio element's duration
//     is the speech's; pressing play advances currentTime and moves the playhead with it, pause stops;
//   - the 3D panel loads (three.js inflated from the page) and, after each seek (set currentTime, wait
//     for "seeked"), the character's joints and face weights in the page's scene are what three.js
//     GLTFLoader computes for the output file at the time the page shows (a second page loading the
//     file with node_modules' three.js, not the page's copy), and lids are shut at the schedule's
//     blinks; a click on the lanes seeks there;
//   - the panel draws the character (not a blank canvas) and its picture changes between two times;
//   - no console errors or warnings, no page errors, no request outside the page.
// Screenshots of the page at two playhead times are left in WORK (report-media-*.png) to look at.
//   node tests/test_report_media.mjs PROMANIM_EXE SOURCE_DIR WORK
// Exit status: 0 pass, 1 fail, 77 skipped (chromium, node_modules, or three.js in this build missing).
import fs from 'node:fs';
import path from 'node:path';
import zlib from 'node:zlib';
import { execFileSync } from 'node:child_process';
import { Checks, browserTools, launchChromium, scriptArgs } from './browser_support.mjs';

const [exe, sourceDir, work] = scriptArgs('test_report_media.mjs', ['PROMANIM_EXE', 'SOURCE_DIR', 'WORK']);
const { playwright, modules } = browserTools(sourceDir, ['three/build/three.module.js'],
  'node_modules/playwright-core or three');

const checks = new Checks();
const check = checks.check;

// ---- The page and what it embeds ----------------------------------------------------------------
fs.mkdirSync(work, { recursive: true });
const html = path.join(work, 'report-media.html');
const glb = path.join(work, 'report-media.glb');
const schedulePath = path.join(work, 'report-media.schedule.json');
execFileSync(exe, [path.join(sourceDir, 'examples/speech.wav'), '--rig', path.join(sourceDir, 'rigs/pim.glb'),
  '--profile', path.join(sourceDir, 'profiles/pim.json'), '-o', glb, '--schedule-out', schedulePath,
  '--report', html, '--report-media', '--quiet'], { stdio: 'inherit' });
const page_text = fs.readFileSync(html, 'utf8');
const schedule = JSON.parse(fs.readFileSync(schedulePath, 'utf8'));

const between = (text, start, end) => {
  const a = text.indexOf(start);
  if (a < 0) return null;
  const b = text.indexOf(end, a + start.length);
  return b < 0 ? null : text.slice(a + start.length, b);
};
const modelAttrs = /<script type="application\/octet-stream" id="model"[^>]*>/.exec(page_text);
const modelBase64 = modelAttrs ? between(page_text, modelAttrs[0], '</script>') : null;
const oggBase64 = between(page_text, 'src="data:audio/ogg;base64,', '"');
const threeJson = between(page_text, '<script type="application/json" id="three-modules">', '</script>');
check(modelBase64 !== null && /data-encoding="deflate"/.test(modelAttrs[0]) &&
  Buffer.compare(zlib.inflateSync(Buffer.from(modelBase64, 'base64')), fs.readFileSync(glb)) === 0,
  'the page embeds the output glb byte for byte (deflate-compressed)');
const ogg = oggBase64 ? Buffer.from(oggBase64, 'base64') : Buffer.alloc(0);
check(ogg.subarray(0, 4).toString('latin1') === 'OggS' && ogg.includes(Buffer.from('\x01vorbis', 'latin1')),
  `the page embeds an Ogg Vorbis stream (${ogg.length} bytes)`);
if (!threeJson) {
  console.log('SKIPPED (tool: npm packages): this promanim was configured without node_modules/three, so its page has ' +
    'no 3D panel (run scripts/setup.sh, then scripts/build.sh)');
  process.exit(77);
}
const kb = (n) => (n / 1024).toFixed(0) + ' KiB';
console.log(`note: page ${kb(page_text.length)}: audio ${kb(oggBase64.length)}, model ${kb(modelBase64.length)}, ` +
  `three.js ${kb(threeJson.length)} (base64), for ${schedule.duration_s} s of speech`);

// ---- Helpers that run in both pages ------------------------------------------------------------
// World rotations of a few joints and every face weight (by mesh and target name) of a loaded scene.
const poseSampler = `window.__samplePose = function (root, names) {
  root.updateMatrixWorld(true);
  const out = { bones: {}, weights: {} };
  for (const n of names) {
    const o = root.getObjectByName(n);
    if (!o) { out.bones[n] = null; continue; }
    const q = o.quaternion.clone();
    o.getWorldQuaternion(q);
    out.bones[n] = [q.x, q.y, q.z, q.w];
  }
  root.traverse(function (o) {
    if (!o.isMesh || !o.morphTargetDictionary) return;
    for (const [k, i] of Object.entries(o.morphTargetDictionary)) out.weights[o.name + ':' + k] = o.morphTargetInfluences[i];
  });
  return out;
};`;
const bones = ['Head', 'Neck', 'Hand_L', 'Hand_R', 'Jaw', 'Hips'];
const angleDeg = (a, b) => 2 * Math.acos(Math.min(1, Math.abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]))) * 180 / Math.PI;
const compare = (mine, reference) => {
  let worstQ = 0, worstWeight = 0, missing = [];
  for (const n of bones) {
    if (!reference.bones[n]) continue;
    if (!mine.bones[n]) { missing.push(n); continue; }
    // Component by component, sign-aligned (q and -q are one rotation): acos of a dot product near 1
    // would turn float rounding into hundredths of a degree.
    const a = mine.bones[n], b = reference.bones[n];
    const sign = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0 ? -1 : 1;
    worstQ = Math.max(worstQ, ...a.map((v, i) => Math.abs(v - sign * b[i])));
  }
  for (const [k, w] of Object.entries(reference.weights)) {
    if (!(k in mine.weights)) { missing.push(k); continue; }
    worstWeight = Math.max(worstWeight, Math.abs(mine.weights[k] - w));
  }
  return { worstQ, worstWeight, missing };
};

// A PNG screenshot (8-bit RGB/RGBA, not interlaced, as chromium writes them) as RGBA pixels.
const decodePng = (png) => {
  let at = 8, width = 0, height = 0, type = 0;
  const idat = [];
  while (at < png.length) {
    const length = png.readUInt32BE(at), kind = png.toString('latin1', at + 4, at + 8);
    const data = png.subarray(at + 8, at + 8 + length);
    if (kind === 'IHDR') { width = data.readUInt32BE(0); height = data.readUInt32BE(4); type = data[9]; }
    if (kind === 'IDAT') idat.push(data);
    at += 12 + length;
  }
  const channels = type === 6 ? 4 : 3, stride = width * channels;
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const out = Buffer.alloc(width * height * 4);
  let previous = Buffer.alloc(stride);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const line = Buffer.from(raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1)));
    for (let i = 0; i < stride; i++) {
      const a = i >= channels ? line[i - channels] : 0, b = previous[i], c = i >= channels ? previous[i - channels] : 0;
      const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
      const predictor = [0, a, b, (a + b) >> 1, pa <= pb && pa <= pc ? a : pb <= pc ? b : c][filter];
      line[i] = (line[i] + predictor) & 255;
    }
    for (let x = 0; x < width; x++)
      for (let k = 0; k < 4; k++) out[(y * width + x) * 4 + k] = k < channels ? line[x * channels + k] : 255;
    previous = line;
  }
  return { width, height, pixels: out };
};
const background = [0xee, 0xf1, 0xf5];
const drawnFraction = (img) => {
  let drawn = 0;
  for (let i = 0; i < img.pixels.length; i += 4)
    if (Math.abs(img.pixels[i] - background[0]) + Math.abs(img.pixels[i + 1] - background[1]) +
        Math.abs(img.pixels[i + 2] - background[2]) > 24) drawn++;
  return drawn / (img.width * img.height);
};
const changedFraction = (a, b) => {
  let changed = 0;
  for (let i = 0; i < a.pixels.length; i += 4)
    if (Math.abs(a.pixels[i] - b.pixels[i]) + Math.abs(a.pixels[i + 1] - b.pixels[i + 1]) +
        Math.abs(a.pixels[i + 2] - b.pixels[i + 2]) > 24) changed++;
  return changed / (a.width * a.height);
};

let browser;
try {
  browser = await launchChromium(playwright, ['--mute-audio']);

  // ---- The reference: three.js from node_modules loads the output file in a page of its own -----
  const host = 'http://promanim.invalid';
  const reference = await browser.newPage();
  await reference.addInitScript(poseSampler);
  await reference.route('**/*', (route) => {
    const url = new URL(route.request().url());
    if (url.origin !== host) return route.abort();
    if (url.pathname === '/') {
      return route.fulfill({ contentType: 'text/html', body: `<!doctype html><html><head><meta charset="utf-8">
<script type="importmap">{"imports": {"three": "/modules/three/build/three.module.js", "three/addons/": "/modules/three/examples/jsm/"}}</script>
</head><body><script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
const gltf = await new GLTFLoader().loadAsync('/file.glb');
const mixer = new THREE.AnimationMixer(gltf.scene);
const clip = gltf.animations[0];
mixer.clipAction(clip).setLoop(THREE.LoopOnce, 1).play();
window.referenceInfo = { animations: gltf.animations.map((a) => a.name), duration: clip.duration };
window.referenceAt = (t, names) => { mixer.setTime(t); return window.__samplePose(gltf.scene, names); };
</script></body></html>` });
    }
    let file = null;
    if (url.pathname === '/file.glb') file = glb;
    else if (url.pathname.startsWith('/modules/')) file = path.join(modules, decodeURIComponent(url.pathname.slice(9)));
    if (!file || (file !== glb && !file.startsWith(modules + path.sep)) || !fs.existsSync(file))
      return route.fulfill({ status: 404, body: 'not found' });
    return route.fulfill({ contentType: file.endsWith('.js') ? 'text/javascript' : 'model/gltf-binary', body: fs.readFileSync(file) });
  });
  await reference.goto(host + '/');
  await reference.waitForFunction(() => window.referenceInfo !== undefined);
  const referenceInfo = await reference.evaluate(() => window.referenceInfo);
  check(referenceInfo.animations[0] === 'promanim', `three.js finds the baked animation first (${referenceInfo.animations.slice(0, 3).join(', ')}...)`);
  const referenceAt = (t) => reference.evaluate(([time, names]) => window.referenceAt(time, names), [t, bones]);

  // ---- The review page ---------------------------------------------------------------------------
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  await page.addInitScript(poseSampler);
  const problems = [];
  const outside = [];
  page.on('console', (m) => {
    if (m.type() !== 'error' && m.type() !== 'warning') return;
    // Chromium's own GL driver diagnostics from SwiftShader (software WebGL), not the page's messages.
    if (/^\[\.WebGL-[0-9a-fx]+\]GL Driver Message/.test(m.text())) return;
    problems.push(m.type() + ': ' + m.text());
  });
  page.on('pageerror', (e) => problems.push('page error: ' + e.message));
  page.on('request', (r) => {
    const url = r.url();
    if (url !== 'file://' + html && !url.startsWith('data:') && !url.startsWith('blob:')) outside.push(url);
  });
  await page.route('**/*', (route) => {
    const url = route.request().url();
    if (url === 'file://' + html || url.startsWith('data:') || url.startsWith('blob:')) return route.continue();
    return route.abort();
  });
  await page.goto('file://' + html, { waitUntil: 'load' });
  await page.waitForFunction(() => window.promanimReview && window.promanimReview.ready);
  await page.evaluate(() => window.promanimReview.ready);
  const state = await page.evaluate(() => ({ viewer: window.promanimReview.viewer, reason: window.promanimReview.reason }));
  check(state.viewer === 'ready', `the 3D panel is ready (${state.viewer}${state.reason ? ': ' + state.reason : ''})`);
  const status = await page.locator('#viewer-status').textContent();
  check(/three\.js 0\.\d+\.\d+/.test(status ?? ''), `the panel names three.js and the model: "${status}"`);

  // The audio: its duration is the speech's, play advances it and the playhead follows.
  await page.waitForFunction(() => Number.isFinite(window.promanimReview.audio.duration));
  const audioDuration = await page.evaluate(() => window.promanimReview.audio.duration);
  check(Math.abs(audioDuration - schedule.duration_s) < 0.05,
    `the audio element lasts ${audioDuration.toFixed(3)} s, the speech ${schedule.duration_s} s`);
  const playheadX = () => page.evaluate(() => Number(document.getElementById('playhead').getAttribute('x1')));
  const x0 = await playheadX();
  await page.click('#play');
  await page.waitForFunction(() => window.promanimReview.shownTime > 0.3, null, { timeout: 20000 });
  const during = await page.evaluate(() => ({ t: window.promanimReview.shownTime, paused: window.promanimReview.audio.paused,
    label: document.getElementById('play').textContent }));
  const x1 = await playheadX();
  await page.waitForFunction((t) => window.promanimReview.shownTime > t + 0.3, during.t, { timeout: 20000 });
  const x2 = await playheadX();
  check(!during.paused && /pause/.test(during.label), `playing: the button reads "${during.label}"`);
  check(x0 < x1 && x1 < x2, `the playhead moves across the lanes while playing (x ${x0} -> ${x1} -> ${x2})`);
  await page.click('#play');
  await page.waitForFunction(() => window.promanimReview.audio.paused);
  const paused = await page.evaluate(() => ({ t: window.promanimReview.audio.currentTime, shown: window.promanimReview.shownTime,
    x: Number(document.getElementById('playhead').getAttribute('x1')), expected: window.promanimReview.timeToX(window.promanimReview.audio.currentTime) }));
  check(paused.t > during.t && Math.abs(paused.shown - paused.t) < 1e-9 && Math.abs(paused.x - paused.expected) < 0.01,
    `paused at ${paused.t.toFixed(3)} s: the page shows that time and the playhead is there (x ${paused.x})`);

  // Seeking: the page's character is the file's pose at the time shown.
  // Sets currentTime and resolves on the audio's "seeked" (the page's own handler has run by then).
  const seekTo = (t) => page.evaluate(([time, names]) => new Promise((resolve) => {
    const review = window.promanimReview;
    review.audio.addEventListener('seeked', () => resolve({ shown: review.shownTime, pose: window.__samplePose(review.three.root, names),
      x: Number(document.getElementById('playhead').getAttribute('x1')), expectedX: review.timeToX(review.shownTime) }), { once: true });
    review.audio.currentTime = time;
  }), [t, bones]);
  const headClips = schedule.clips.filter((c) => c.set === 'head').slice(0, 4);
  const blinks = schedule.blinks.slice(0, 4);
  const times = [...headClips.map((c) => c.stroke_s), ...blinks.map((b) => b.start_s + b.close_s)];
  for (let t = 1.25; t < schedule.duration_s; t += 7.5) times.push(t);
  let worstQ = 0, worstWeight = 0, worstShift = 0, worstX = 0;
  const missing = new Set();
  const shownAt = {};
  for (const t of times) {
    const r = await seekTo(t);
    const ref = await referenceAt(r.shown);
    const c = compare(r.pose, ref);
    worstQ = Math.max(worstQ, c.worstQ);
    worstWeight = Math.max(worstWeight, c.worstWeight);
    worstShift = Math.max(worstShift, Math.abs(r.shown - t));
    worstX = Math.max(worstX, Math.abs(r.x - r.expectedX));
    c.missing.forEach((m) => missing.add(m));
    shownAt[t] = r.pose;
  }
  const referenceBones = (await referenceAt(1)).bones;
  check(bones.filter((n) => referenceBones[n]).length >= 4, `the file has the compared joints (${bones.filter((n) => referenceBones[n]).join(', ')})`);
  check(missing.size === 0, 'every joint and face weight of the file is in the page\'s scene' + (missing.size ? ': missing ' + [...missing].join(', ') : ''));
  check(worstShift < 0.005, `each seek shows the time asked for (worst ${(worstShift * 1000).toFixed(2)} ms off)`);
  check(worstX < 0.01, 'the playhead stands at the time shown after each seek');
  check(worstQ < 1e-5 && worstWeight < 1e-5,
    `at ${times.length} seeks the page's joint rotations and face weights are three.js GLTFLoader's for the file at that ` +
    `time (worst quaternion component ${worstQ.toExponential(1)}, weight ${worstWeight.toExponential(1)})`);
  // Against the schedule: lids shut at each blink's fully closed moment, the head away from its
  // pose at the clip's start at each head stroke.
  for (const b of blinks) {
    const pose = shownAt[b.start_s + b.close_s];
    const lid = Math.max(...Object.entries(pose.weights).filter(([k]) => /:eyeBlinkLeft$/.test(k)).map(([, w]) => w));
    check(lid > 0.8, `blink at ${b.start_s.toFixed(2)} s: the page shows the lid shut (weight ${lid.toFixed(2)})`);
  }
  for (const c of headClips) {
    const start = await seekTo(c.start_s);
    const turn = angleDeg(start.pose.bones.Head, shownAt[c.stroke_s].bones.Head);
    check(turn > 1.5, `head clip ${c.clip}: the page's head has turned ${turn.toFixed(1)} deg from ${c.start_s.toFixed(2)} s to its stroke ${c.stroke_s.toFixed(2)} s`);
  }

  // A seek from outside the lanes (here a script; the audio's own controls alike) scrolls them so the
  // playhead is in view while "follow the playhead" is on.
  await page.evaluate(() => { document.getElementById('timeline').parentElement.scrollLeft = 0; });
  const far = schedule.duration_s - 2;
  await seekTo(far);
  const inView = await page.evaluate(() => {
    const head = document.getElementById('playhead').getBoundingClientRect();
    const lanes = document.getElementById('timeline').parentElement.getBoundingClientRect();
    return head.left >= lanes.left && head.right <= lanes.right;
  });
  check(inView, `after a seek to ${far.toFixed(1)} s the playhead is in view on the lanes`);

  // A click on the lanes seeks to the time under the pointer.
  await page.evaluate(() => { document.getElementById('timeline').parentElement.scrollLeft = 0; });
  const clickAt = 6.0;
  const target = await page.evaluate((t) => {
    const svg = document.getElementById('timeline');
    const box = svg.getBoundingClientRect(), scroller = svg.parentElement.getBoundingClientRect();
    const x = box.left + window.promanimReview.timeToX(t) * (box.width / svg.viewBox.baseVal.width);
    return { x, y: box.top + 200, visible: x > scroller.left && x < scroller.right };
  }, clickAt);
  check(target.visible, `${clickAt} s is in view on the lanes`);
  const seeked = page.evaluate(() => new Promise((resolve) => window.promanimReview.audio.addEventListener('seeked',
    () => resolve(window.promanimReview.shownTime), { once: true })));
  await page.mouse.click(target.x, target.y);
  const clicked = await seeked;
  check(Math.abs(clicked - clickAt) < 0.02, `a click on the lanes at ${clickAt} s seeks there (${clicked.toFixed(3)} s)`);
  const afterClick = await page.evaluate((names) => window.__samplePose(window.promanimReview.three.root, names), bones);
  const clickCompare = compare(afterClick, await referenceAt(clicked));
  check(clickCompare.worstQ < 1e-5 && clickCompare.worstWeight < 1e-5, 'after the click the character shows the file\'s pose at that time');

  // Screenshots at two playhead times: a head stroke and a blink. The panel draws the character and
  // its picture changes between them.
  const shots = [headClips[Math.min(2, headClips.length - 1)].stroke_s, blinks[1].start_s + blinks[1].close_s];
  const viewerShots = [];
  for (const t of shots) {
    await seekTo(t);
    await page.evaluate((time) => {
      const svg = document.getElementById('timeline');
      svg.parentElement.scrollLeft = Math.max(0, window.promanimReview.timeToX(time) * (svg.getBoundingClientRect().width / svg.viewBox.baseVal.width) - 200);
    }, t);
    const file = path.join(work, `report-media-${t.toFixed(2)}s.png`);
    await page.screenshot({ path: file });
    viewerShots.push(decodePng(await page.locator('#view3d').screenshot()));
    console.log(`note: screenshot at ${t.toFixed(2)} s: ${file}`);
  }
  const drawn = viewerShots.map(drawnFraction);
  check(drawn.every((d) => d > 0.03), `the 3D panel draws the character (${drawn.map((d) => (100 * d).toFixed(1) + ' %').join(', ')} of its pixels)`);
  const changed = changedFraction(viewerShots[0], viewerShots[1]);
  check(changed > 0.002, `the panel's picture changes between ${shots.map((t) => t.toFixed(2)).join(' s and ')} s (${(100 * changed).toFixed(2)} % of pixels)`);

  check(problems.length === 0, 'no console errors or warnings' + (problems.length ? ': ' + problems.join(' | ') : ''));
  check(outside.length === 0, 'no request outside the page (only data: and blob:)' + (outside.length ? ': ' + outside.join(' ') : ''));
} catch (e) {
  checks.fail(e);
} finally {
  if (browser) await browser.close();
}
checks.exit('ok: the review page plays the audio and the character in step');
