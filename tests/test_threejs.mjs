#!/usr/bin/env node
// promanim's output in three.js (GLTFLoader + @pixiv/three-vrm from package-lock.json) in Debian's
// chromium, headless, driven by playwright-core; three.js and the files are served from disk through
// playwright's router (no server, no network). For the bundled rig and for Godette (VRM 0.x):
//   - the file loads (Godette through VRMLoaderPlugin as a VRM) and animation 0 is the baked one;
//   - an AnimationMixer plays it; at each time Blender sampled (tests/blender_check.py, run by
//     tests/blender_test.sh just before: CTest fixture), the head, hand and jaw joints' world positions
//     and world rotations relative to the first sample, and every face weight, agree with Blender's;
//   - the schedule is where it says: each head clip's stroke turns the head away from its pose at the
//     clip's start, the lids are shut at the end of each blink's closing, the jaw weight follows the
//     schedule's jaw curve.
//   node tests/test_threejs.mjs PROMANIM_EXE SOURCE_DIR WORK
// Exit status: 0 pass, 1 fail, 77 skipped (chromium, node_modules or Blender's samples missing).
import fs from 'node:fs';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { Checks, browserTools, launchChromium, scriptArgs } from './browser_support.mjs';

const [exe, sourceDir, work] = scriptArgs('test_threejs.mjs', ['PROMANIM_EXE', 'SOURCE_DIR', 'WORK']);
const { playwright, modules } = browserTools(sourceDir, ['three/build/three.module.js', '@pixiv/three-vrm/lib/three-vrm.module.js'],
  'node_modules/playwright-core, three or @pixiv/three-vrm');

const checks = new Checks();
const check = checks.check;

// The same files Blender opened, re-made here: promanim is deterministic, so they must be identical.
const cases = [
  { name: 'speech', file: 'speech.glb', rig: path.join(sourceDir, 'rigs/pim.glb'), profile: path.join(sourceDir, 'profiles/pim.json'),
    head: 'Head', hands: ['Hand_L', 'Hand_R'], jaw: 'Jaw', blink: 'eyeBlinkLeft', jawMorph: 'jawOpen', jawMax: 0.7 },
  { name: 'godette', file: 'godette.vrm', rig: path.join(sourceDir, '../shared/rigs/Godette_vrm_v4.vrm'),
    profile: path.join(sourceDir, 'tests/profiles/Godette_vrm_v4.json'), vrm: true,
    head: 'head_Armature', hands: ['hand.l_Armature', 'hand.r_Armature'], jaw: 'neck_Armature', blink: 'blink_left' },
];

const files = {};
for (const c of cases) {
  if (!fs.existsSync(c.rig)) {
    console.log(`note: ${c.rig} is absent: ${c.name} not checked`);
    continue;
  }
  const blenderPath = path.join(work, c.name + '.blender.json');
  if (!fs.existsSync(blenderPath)) {
    console.log(`SKIPPED (tool: blender): ${blenderPath} is missing: the Blender test (blender_import) did not run or Blender is absent`);
    process.exit(77);
  }
  const fresh = path.join(work, 'threejs-' + c.file);
  const schedulePath = path.join(work, 'threejs-' + c.name + '.schedule.json');
  execFileSync(exe, [path.join(sourceDir, 'examples/speech.wav'), '--rig', c.rig, '--profile', c.profile, '-o', fresh,
    '--schedule-out', schedulePath, '--quiet'], { stdio: 'inherit' });
  check(Buffer.compare(fs.readFileSync(fresh), fs.readFileSync(path.join(work, c.file))) === 0,
    `${c.name}: the file three.js loads is byte-identical to the one Blender imported`);
  c.blender = JSON.parse(fs.readFileSync(blenderPath, 'utf8'));
  c.schedule = JSON.parse(fs.readFileSync(schedulePath, 'utf8'));
  files['/files/' + c.file] = fresh;
}

// Unnamed morph targets: three.js keys them "N", Blender "target_N" (both read names from mesh.extras
// only; Godette keeps them in primitive extras). Both become "#N".
const targetKey = (k) => {
  const m = /^(?:target_)?(\d+)$/.exec(k);
  return m ? '#' + m[1] : k;
};
// The key a named target has in both clients: its name, or "#index" when the name is only in a
// primitive's extras.
const glbJson = (file) => {
  const b = fs.readFileSync(file);
  return JSON.parse(b.subarray(20, 20 + b.readUInt32LE(12)).toString('utf8'));
};
const weightKey = (file, name, weights) => {
  if (name in weights) return name;
  for (const mesh of glbJson(file).meshes ?? []) {
    const names = mesh.extras?.targetNames ?? mesh.primitives?.[0]?.extras?.targetNames ?? [];
    if (names.includes(name)) return '#' + names.indexOf(name);
  }
  return undefined;
};

const host = 'http://promanim.invalid';
const importMap = {
  imports: {
    three: '/modules/three/build/three.module.js',
    'three/addons/': '/modules/three/examples/jsm/',
    '@pixiv/three-vrm': '/modules/@pixiv/three-vrm/lib/three-vrm.module.js',
  },
};
const html = `<!doctype html><html><head><meta charset="utf-8">
<script type="importmap">${JSON.stringify(importMap)}</script></head><body>
<script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { VRMLoaderPlugin } from '@pixiv/three-vrm';
// Loads a file, plays animation 0 with an AnimationMixer and samples joints and face weights.
window.sampleFile = async (url, opts) => {
  const loader = new GLTFLoader();
  if (opts.vrm) loader.register((parser) => new VRMLoaderPlugin(parser));
  const gltf = await loader.loadAsync(url);
  const root = gltf.scene;
  root.updateMatrixWorld(true);
  const clip = gltf.animations[0];
  const mixer = new THREE.AnimationMixer(root);
  mixer.clipAction(clip).play();
  // GLTFLoader sanitizes node names for animation bindings ("hand.l_Armature" -> "handl_Armature").
  const byName = (n) => root.getObjectByName(THREE.PropertyBinding.sanitizeNodeName(n));
  const meshes = [];
  root.traverse((o) => { if (o.isMesh && o.morphTargetDictionary) meshes.push(o); });
  const reference = {};
  const out = { animations: gltf.animations.map((a) => a.name), duration: clip.duration, vrm: !!gltf.userData.vrm,
    samples: [] };
  const sampleAt = (t) => {
    mixer.setTime(t);
    root.updateMatrixWorld(true);
    const row = { t, bones: {}, weights: {} };
    for (const n of opts.bones) {
      const o = byName(n);
      if (!o) { row.bones[n] = null; continue; }
      const p = new THREE.Vector3(), q = new THREE.Quaternion(), s = new THREE.Vector3();
      o.matrixWorld.decompose(p, q, s);
      if (!reference[n]) reference[n] = q.clone();
      const rel = q.clone().multiply(reference[n].clone().invert());
      row.bones[n] = { position: p.toArray(), rotation_from_first: [rel.x, rel.y, rel.z, rel.w], world: [q.x, q.y, q.z, q.w] };
    }
    // By target name (three.js and Blender name meshes differently); several primitives of one mesh
    // carry the same weights, the largest stands for them.
    for (const m of meshes)
      for (const [k, i] of Object.entries(m.morphTargetDictionary))
        row.weights[k] = Math.max(row.weights[k] ?? -Infinity, m.morphTargetInfluences[i]);
    return row;
  };
  for (const t of opts.times) out.samples.push(sampleAt(t));
  out.extra = opts.extra.map((t) => sampleAt(t));
  return out;
};
window.ready = true;
</script></body></html>`;

let browser;
try {
  browser = await launchChromium(playwright);
  const page = await browser.newPage();
  const problems = [];
  page.on('console', (m) => { if (m.type() === 'error') problems.push(m.type() + ': ' + m.text()); });
  page.on('pageerror', (e) => problems.push('page error: ' + e.message));
  const outside = [];
  await page.route('**/*', (route) => {
    const url = new URL(route.request().url());
    if (url.origin !== host) {
      outside.push(url.href);
      return route.abort();
    }
    if (url.pathname === '/') return route.fulfill({ contentType: 'text/html', body: html });
    let file = null;
    if (url.pathname.startsWith('/modules/')) file = path.join(modules, decodeURIComponent(url.pathname.slice(9)));
    else if (files[url.pathname]) file = files[url.pathname];
    if (!file || !file.startsWith(modules) && !Object.values(files).includes(file) || !fs.existsSync(file))
      return route.fulfill({ status: 404, body: 'not found' });
    const type = file.endsWith('.js') ? 'text/javascript' : 'application/octet-stream';
    return route.fulfill({ contentType: type, body: fs.readFileSync(file) });
  });
  await page.goto(host + '/', { waitUntil: 'load' });
  await page.waitForFunction(() => window.ready === true);

  for (const c of cases) {
    if (!c.blender) continue;
    const times = c.blender.samples.map((s) => s.t);
    const bones = [c.head, ...c.hands, c.jaw];
    const headClips = c.schedule.clips.filter((k) => k.set === 'head' && k.stroke_s < c.schedule.duration_s).slice(0, 6);
    const blinks = c.schedule.blinks.slice(0, 6);
    // Extra times: each head clip's start and stroke, each blink's fully shut moment, and a jaw grid.
    const extra = [];
    for (const k of headClips) extra.push(k.start_s, k.stroke_s);
    for (const b of blinks) extra.push(b.start_s + b.close_s);
    const jawTimes = [];
    for (let t = 0.05; t < Math.min(20, c.schedule.duration_s); t += 0.1) jawTimes.push(t);
    extra.push(...jawTimes);
    const r = await page.evaluate(([url, opts]) => window.sampleFile(url, opts),
      ['/files/' + c.file, { vrm: !!c.vrm, bones, times, extra }]);
    for (const row of [...r.samples, ...r.extra])
      row.weights = Object.fromEntries(Object.entries(row.weights).map(([k, w]) => [targetKey(k), w]));

    check(r.animations[0] === 'promanim', `${c.name}: animation 0 is the baked one (${r.animations.slice(0, 3).join(', ')}...)`);
    if (c.vrm) check(r.vrm, `${c.name}: three-vrm loads it as a VRM`);
    check(Math.abs(r.duration - c.schedule.duration_s) < 0.1,
      `${c.name}: the clip lasts ${r.duration.toFixed(3)} s, the audio ${c.schedule.duration_s} s`);
    for (const n of bones) check(r.samples[0].bones[n] !== null, `${c.name}: joint ${n} exists in three.js`);

    // Against Blender: positions within 5 mm, rotations from the first sample within 2 degrees (Blender
    // interpolates quaternion keys component-wise, three.js by slerp), weights within 0.02.
    let worstPos = 0, worstDeg = 0, worstWeight = 0, compared = 0, worstAt = '';
    for (let i = 0; i < r.samples.length; i++) {
      const a = r.samples[i], b = c.blender.samples[i];
      for (const n of bones) {
        const pa = a.bones[n].position, pb = b.bones[n].position;
        const d = Math.hypot(pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]);
        const qa = a.bones[n].rotation_from_first, qb = b.bones[n].rotation_from_first;
        const dot = Math.min(1, Math.abs(qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3]));
        const deg = 2 * Math.acos(dot) * 180 / Math.PI;
        if (d > worstPos) { worstPos = d; worstAt = `${n} at ${a.t} s`; }
        worstDeg = Math.max(worstDeg, deg);
        compared++;
      }
      for (const [key, w] of Object.entries(b.weights)) {
        const k = targetKey(key.slice(key.indexOf(':') + 1));  // Blender's "Object:target"
        const mine = a.weights[k];
        if (mine === undefined) { worstWeight = Infinity; worstAt = `weight ${k} missing in three.js`; continue; }
        worstWeight = Math.max(worstWeight, Math.abs(mine - w));
      }
    }
    check(compared > 0 && worstPos < 0.005, `${c.name}: joint positions agree with Blender's at ${r.samples.length} times (worst ${(worstPos * 1000).toFixed(2)} mm, ${worstAt})`);
    check(worstDeg < 2, `${c.name}: joint rotations agree with Blender's (worst ${worstDeg.toFixed(2)} deg)`);
    check(worstWeight < 0.02, `${c.name}: face weights agree with Blender's (worst ${worstWeight.toFixed(4)})`);
    const spread = (xs) => Math.max(...xs) - Math.min(...xs);
    const headMoves = spread(r.samples.map((s) => s.bones[c.head].rotation_from_first[3]));
    check(headMoves > 1e-4, `${c.name}: the head moves over the samples`);

    // Against the schedule.
    let e = 0;
    const angle = (qa, qb) => 2 * Math.acos(Math.min(1, Math.abs(qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3]))) * 180 / Math.PI;
    for (const k of headClips) {
      const start = r.extra[e++], stroke = r.extra[e++];
      const turn = angle(start.bones[c.head].world, stroke.bones[c.head].world);
      check(turn > 1.5, `${c.name}: head clip ${k.clip} at ${k.stroke_s.toFixed(2)} s: the head has turned ${turn.toFixed(1)} deg since its start ${k.start_s.toFixed(2)} s`);
    }
    if (!headClips.length) console.log(`note: ${c.name} has no head clips in its schedule`);
    const blinkKey = weightKey(files['/files/' + c.file], c.blink, r.samples[0].weights);
    check(blinkKey !== undefined, `${c.name}: the face has the blink target ${c.blink}`);
    for (const b of blinks) {
      const s = r.extra[e++];
      const w = blinkKey ? s.weights[blinkKey] : 0;
      check(w > 0.8, `${c.name}: blink at ${b.start_s.toFixed(2)} s: lid weight ${w.toFixed(2)} when it should be shut (${(b.start_s + b.close_s).toFixed(2)} s)`);
    }
    if (c.jawMorph) {
      const jawKey = weightKey(files['/files/' + c.file], c.jawMorph, r.samples[0].weights);
      const curve = c.schedule.jaw_open;
      const expected = [], got = [];
      for (const t of jawTimes) {
        const s = r.extra[e++];
        const i = Math.min(curve.values.length - 1, Math.max(0, Math.round((t - curve.start_s) / curve.step_s)));
        expected.push(curve.values[i]);
        got.push(s.weights[jawKey]);
      }
      const mean = (xs) => xs.reduce((a, b) => a + b, 0) / xs.length;
      const me = mean(expected), mg = mean(got);
      let sxy = 0, sxx = 0, syy = 0;
      for (let i = 0; i < got.length; i++) {
        sxy += (expected[i] - me) * (got[i] - mg);
        sxx += (expected[i] - me) ** 2;
        syy += (got[i] - mg) ** 2;
      }
      const corr = sxy / Math.sqrt(sxx * syy);
      check(corr > 0.9, `${c.name}: ${c.jawMorph} follows the schedule's jaw curve (correlation ${corr.toFixed(3)} over ${got.length} times)`);
      check(Math.max(...got) <= c.jawMax + 1e-3, `${c.name}: ${c.jawMorph} stays within the profile's max ${c.jawMax}`);
    }
  }
  check(problems.length === 0, 'no console errors: ' + problems.join(' | '));
  check(outside.length === 0, 'no request outside the test page: ' + outside.join(' '));
} catch (err) {
  checks.fail(err);
} finally {
  if (browser) await browser.close();
}
checks.exit('ok: three.js plays the baked animation as Blender does');
