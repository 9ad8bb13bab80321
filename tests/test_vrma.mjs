#!/usr/bin/env node
// promanim's VRM animation (.vrma) played by @pixiv/three-vrm-animation (VRMAnimationLoaderPlugin +
// createVRMAnimationClip) on two VRM avatars in Debian's chromium, headless (playwright-core, files
// served from disk, no network): Godette (VRM 0.x, ../shared/rigs) and the bundled rigs/pim.vrm (VRM 1.0,
// bound in T-pose). For each, promanim writes the avatar's .glb and the .vrma from the same run, then:
//   - three-vrm-animation reads the file: humanoid rotation tracks, the hips translation, the expression
//     presets aa ih ou ee oh blink blinkLeft blinkRight and a look-at track;
//   - retargeted onto the avatar through three-vrm's normalized rig, the head, upper and lower arms,
//     hands and spine turn as in the .glb baked for that avatar (world rotations since the rest pose,
//     within 3 degrees at 40 times): the normalized-space convention and the VRM 0.x turn are right;
//   - at each head clip's stroke the head has turned since the clip's start, at the shut moment of each
//     blink the blink expression is near 1 and the lid morph the avatar binds to it is closed, the mouth
//     expression aa follows the schedule's jaw curve; on Godette the mouth and lid morphs the expressions
//     drive agree with the .glb's face weights;
//   - the look-at moves (three-vrm's lookAt yaw).
//   node tests/test_vrma.mjs PROMANIM_EXE SOURCE_DIR WORK
// Exit status: 0 pass, 1 fail, 77 skipped (chromium or node_modules missing).
import fs from 'node:fs';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { Checks, browserTools, launchChromium, scriptArgs } from './browser_support.mjs';

const [exe, sourceDir, work] = scriptArgs('test_vrma.mjs', ['PROMANIM_EXE', 'SOURCE_DIR', 'WORK']);
const { playwright, modules } = browserTools(sourceDir, ['three/build/three.module.js', '@pixiv/three-vrm/lib/three-vrm.module.js',
  '@pixiv/three-vrm-animation/lib/three-vrm-animation.module.js'],
  'node_modules/playwright-core, three, @pixiv/three-vrm or @pixiv/three-vrm-animation');
fs.mkdirSync(work, { recursive: true });

const checks = new Checks();
const check = checks.check;

const speech = path.join(sourceDir, 'examples/speech.wav');
const pimProfile = path.join(work, 'vrma-pim.json');
const cases = [
  { name: 'godette', rig: path.join(sourceDir, '../shared/rigs/Godette_vrm_v4.vrm'),
    profile: path.join(sourceDir, 'tests/profiles/Godette_vrm_v4.json'), v0: true,
    // Morphs the mouth and blink expressions bind, compared with the .glb's weights of the same morphs.
    faceMorphs: ['blink_left', 'blink_right', 'ah', 'ih', 'uu', 'ee', 'oh'] },
  { name: 'pim', rig: path.join(sourceDir, 'rigs/pim.vrm'), profile: pimProfile, faceMorphs: [] },
];
const bones = ['head', 'neck', 'spine', 'chest', 'leftUpperArm', 'rightUpperArm', 'leftLowerArm', 'rightLowerArm', 'leftHand', 'rightHand'];

const files = {};
for (const c of cases) {
  if (!fs.existsSync(c.rig)) {
    console.log(`note: ${c.rig} is absent: ${c.name} not checked`);
    continue;
  }
  if (c.profile === pimProfile)
    execFileSync(exe, ['init-profile', '--rig', c.rig, '-o', pimProfile], { stdio: ['ignore', 'ignore', 'ignore'] });
  const glb = path.join(work, `vrma-${c.name}.vrm`);
  const vrma = path.join(work, `vrma-${c.name}.vrma`);
  const schedule = path.join(work, `vrma-${c.name}.schedule.json`);
  execFileSync(exe, [speech, '--rig', c.rig, '--profile', c.profile, '-o', glb, '--vrma', vrma, '--schedule-out', schedule,
    '--quiet'], { stdio: 'inherit' });
  c.schedule = JSON.parse(fs.readFileSync(schedule, 'utf8'));
  // The keys three.js gives the compared morphs: its dictionary uses mesh.extras.targetNames, else indices
  // (Godette keeps its names in primitive extras).
  const bytes = fs.readFileSync(c.rig);
  const doc = JSON.parse(bytes.subarray(20, 20 + bytes.readUInt32LE(12)).toString('utf8'));
  c.morphKeys = [];
  (doc.meshes ?? []).forEach((mesh, m) => {
    const own = mesh.extras?.targetNames;
    const names = own ?? mesh.primitives?.[0]?.extras?.targetNames ?? [];
    names.forEach((n, i) => { if (c.faceMorphs.includes(n)) c.morphKeys.push({ name: n, key: m + '|' + (own ? n : String(i)) }); });
  });
  files[`/files/${c.name}.avatar.vrm`] = c.rig;
  files[`/files/${c.name}.baked.vrm`] = glb;
  files[`/files/${c.name}.vrma`] = vrma;
  c.ready = true;
}

const host = 'http://promanim.invalid';
const importMap = {
  imports: {
    three: '/modules/three/build/three.module.js',
    'three/addons/': '/modules/three/examples/jsm/',
    '@pixiv/three-vrm': '/modules/@pixiv/three-vrm/lib/three-vrm.module.js',
    '@pixiv/three-vrm-animation': '/modules/@pixiv/three-vrm-animation/lib/three-vrm-animation.module.js',
  },
};
const html = `<!doctype html><html><head><meta charset="utf-8">
<script type="importmap">${JSON.stringify(importMap)}</script></head><body>
<script type="module">
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { VRMLoaderPlugin } from '@pixiv/three-vrm';
import { VRMAnimationLoaderPlugin, VRMLookAtQuaternionProxy, createVRMAnimationClip } from '@pixiv/three-vrm-animation';

const loadVrm = async (url) => {
  const loader = new GLTFLoader();
  loader.register((parser) => new VRMLoaderPlugin(parser));
  const gltf = await loader.loadAsync(url);
  gltf.userData.vrm.parser = gltf.parser;
  return gltf.userData.vrm;
};
// World rotation of each raw humanoid bone, and morph weights keyed "glTF mesh index|three.js target key".
const pose = (vrm, bones) => {
  vrm.scene.updateMatrixWorld(true);
  const out = { bones: {}, morphs: {} };
  for (const b of bones) {
    const o = vrm.humanoid.getRawBoneNode(b);
    if (!o) { out.bones[b] = null; continue; }
    const q = new THREE.Quaternion();
    o.getWorldQuaternion(q);
    out.bones[b] = [q.x, q.y, q.z, q.w];
  }
  vrm.scene.traverse((m) => {
    if (!m.isMesh || !m.morphTargetDictionary) return;
    const mesh = vrm.parser.associations.get(m)?.meshes;
    for (const [k, i] of Object.entries(m.morphTargetDictionary))
      out.morphs[mesh + '|' + k] = Math.max(out.morphs[mesh + '|' + k] ?? -Infinity, m.morphTargetInfluences[i]);
  });
  return out;
};
window.sample = async (name, opts) => {
  // The .vrma on the avatar, through three-vrm's normalized rig.
  const vrm = await loadVrm('/files/' + name + '.avatar.vrm');
  const vloader = new GLTFLoader();
  vloader.register((parser) => new VRMAnimationLoaderPlugin(parser));
  const vgltf = await vloader.loadAsync('/files/' + name + '.vrma');
  const anim = vgltf.userData.vrmAnimations?.[0];
  const info = { loaded: !!anim };
  if (!anim) return info;
  info.rotationTracks = [...anim.humanoidTracks.rotation.keys()];
  info.translationTracks = [...anim.humanoidTracks.translation.keys()];
  info.presets = [...anim.expressionTracks.preset.keys()];
  info.lookAt = !!anim.lookAtTrack;
  info.metaVersion = vrm.meta.metaVersion;
  const proxy = new VRMLookAtQuaternionProxy(vrm.lookAt);
  proxy.name = 'VRMLookAtQuaternionProxy';
  vrm.scene.add(proxy);
  const clip = createVRMAnimationClip(anim, vrm);
  info.duration = clip.duration;
  const mixer = new THREE.AnimationMixer(vrm.scene);
  mixer.clipAction(clip).play();
  const rest = pose(vrm, opts.bones);
  // The .glb baked for the same avatar, played as is (animation 0).
  const bakedLoader = new GLTFLoader();
  bakedLoader.register((parser) => new VRMLoaderPlugin(parser));
  const bakedGltf = await bakedLoader.loadAsync('/files/' + name + '.baked.vrm');
  const b = bakedGltf.userData.vrm;
  b.parser = bakedGltf.parser;
  const bMixer = new THREE.AnimationMixer(bakedGltf.scene);
  bMixer.clipAction(bakedGltf.animations[0]).play();
  const bakedRest = pose(b, opts.bones);
  info.rest = rest;
  info.bakedRest = bakedRest;
  info.samples = opts.times.map((t) => {
    mixer.setTime(t);
    vrm.update(0);
    const row = pose(vrm, opts.bones);
    row.t = t;
    row.expressions = {};
    for (const e of ['aa', 'ih', 'ou', 'ee', 'oh', 'blink', 'blinkLeft', 'blinkRight'])
      row.expressions[e] = vrm.expressionManager.getValue(e);
    row.yaw = vrm.lookAt.yaw;
    row.pitch = vrm.lookAt.pitch;
    bMixer.setTime(t);
    row.baked = pose(b, opts.bones);
    return row;
  });
  return info;
};
window.ready = true;
</script></body></html>`;

const angle = (qa, qb) => 2 * Math.acos(Math.min(1, Math.abs(qa[0] * qb[0] + qa[1] * qb[1] + qa[2] * qb[2] + qa[3] * qb[3]))) * 180 / Math.PI;
const mul = (a, b) => [
  a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1],
  a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0],
  a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3],
  a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2]];
const inv = (q) => [-q[0], -q[1], -q[2], q[3]];
// The bone's world rotation since its rest: what both files make it do, whatever its local frame.
const sinceRest = (q, rest) => mul(q, inv(rest));

let browser;
try {
  browser = await launchChromium(playwright);
  const page = await browser.newPage();
  const problems = [];
  // three-vrm's own note on loading Godette (a VRM 0.x look-at curve it ignores) is about the avatar, not the .vrma.
  const avatarNote = /Curves of LookAtDegreeMap defined in VRM 0\.0 are not supported/;
  page.on('console', (m) => {
    if ((m.type() === 'error' || m.type() === 'warning') && !avatarNote.test(m.text())) problems.push(m.type() + ': ' + m.text());
  });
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
    if (!c.ready) continue;
    const s = c.schedule;
    const headClips = s.clips.filter((k) => k.set === 'head' && k.stroke_s < s.duration_s).slice(0, 6);
    const armClips = s.clips.filter((k) => k.set === 'arms' && k.stroke_s < s.duration_s).slice(0, 4);
    const blinks = s.blinks.slice(0, 6);
    const grid = [];
    for (let t = 0.05; t < Math.min(20, s.duration_s); t += 0.1) grid.push(t);
    const times = [...grid];
    for (const k of [...headClips, ...armClips]) times.push(k.start_s, k.stroke_s);
    for (const b of blinks) times.push(b.start_s + b.close_s);
    const r = await page.evaluate(([name, opts]) => window.sample(name, opts), [c.name, { bones, times }]);
    check(r.loaded, `${c.name}: three-vrm-animation reads the .vrma (VRMC_vrm_animation)`);
    if (!r.loaded) continue;
    check(c.v0 ? r.metaVersion === '0' : r.metaVersion === '1', `${c.name}: the avatar is VRM ${r.metaVersion === '0' ? '0.x' : '1.0'}`);
    for (const b of ['hips', 'spine', 'head', 'leftUpperArm', 'rightLowerArm', 'leftHand'])
      check(r.rotationTracks.includes(b), `${c.name}: a rotation track for ${b}`);
    check(r.translationTracks.length === 1 && r.translationTracks[0] === 'hips', `${c.name}: the hips translate (and nothing else does)`);
    for (const e of ['aa', 'ih', 'ou', 'ee', 'oh', 'blink', 'blinkLeft', 'blinkRight'])
      check(r.presets.includes(e), `${c.name}: expression preset ${e}`);
    check(r.lookAt, `${c.name}: a look-at track`);
    check(Math.abs(r.duration - s.duration_s) < 0.1, `${c.name}: the clip lasts ${r.duration.toFixed(3)} s, the audio ${s.duration_s} s`);

    const rows = r.samples;
    const at = (t) => rows.find((row) => row.t === t);
    // Retargeted motion against the .glb of the same run on the same avatar.
    let worst = 0, worstAt = '', compared = 0;
    for (const row of rows.slice(0, grid.length).filter((_, i) => i % 5 === 0))
      for (const b of bones) {
        if (!row.bones[b] || !row.baked.bones[b]) continue;
        const d = angle(sinceRest(row.bones[b], r.rest.bones[b]), sinceRest(row.baked.bones[b], r.bakedRest.bones[b]));
        if (d > worst) { worst = d; worstAt = `${b} at ${row.t.toFixed(2)} s`; }
        compared++;
      }
    check(compared > 100 && worst < 3, `${c.name}: bones turn as in the .glb of the same run (${compared} comparisons, worst ${worst.toFixed(2)} deg, ${worstAt})`);
    const moved = Math.max(...rows.map((row) => angle(row.bones.head, r.rest.bones.head)));
    check(moved > 2, `${c.name}: the head moves (up to ${moved.toFixed(1)} deg from rest)`);

    for (const k of headClips) {
      const turn = angle(at(k.start_s).bones.head, at(k.stroke_s).bones.head);
      check(turn > 1.5, `${c.name}: head clip ${k.clip} at ${k.stroke_s.toFixed(2)} s: the head has turned ${turn.toFixed(1)} deg since ${k.start_s.toFixed(2)} s`);
    }
    check(headClips.length > 0, `${c.name}: the schedule has head clips to check`);
    for (const k of armClips) {
      const side = k.clip.includes('right') ? 'right' : 'left';
      const turn = Math.max(angle(at(k.start_s).bones[side + 'LowerArm'], at(k.stroke_s).bones[side + 'LowerArm']),
        angle(at(k.start_s).bones[side + 'UpperArm'], at(k.stroke_s).bones[side + 'UpperArm']),
        angle(at(k.start_s).bones.leftLowerArm, at(k.stroke_s).bones.leftLowerArm),
        angle(at(k.start_s).bones.rightLowerArm, at(k.stroke_s).bones.rightLowerArm));
      check(turn > 1, `${c.name}: arm clip ${k.clip} at ${k.stroke_s.toFixed(2)} s: an arm has turned ${turn.toFixed(1)} deg since ${k.start_s.toFixed(2)} s`);
    }
    for (const b of blinks) {
      const row = at(b.start_s + b.close_s);
      const e = Math.max(row.expressions.blink, row.expressions.blinkLeft, row.expressions.blinkRight);
      check(e > 0.8, `${c.name}: blink at ${b.start_s.toFixed(2)} s: the blink expression is ${e.toFixed(2)} when the lids should be shut`);
    }
    check(blinks.length > 0, `${c.name}: the schedule has blinks to check`);
    const before = blinks.filter((b, i) => i === 0 || b.start_s - 0.3 > blinks[i - 1].start_s + blinks[i - 1].close_s + blinks[i - 1].open_s);
    // Open eyes between blinks: sampled on the grid away from every blink.
    const openRows = rows.slice(0, grid.length).filter((row) => s.blinks.every((b) => row.t < b.start_s - 0.05 || row.t > b.start_s + b.close_s + b.open_s + 0.05));
    const openMax = Math.max(...openRows.map((row) => Math.max(row.expressions.blink, row.expressions.blinkLeft, row.expressions.blinkRight)));
    check(openRows.length > 20 && openMax < 0.05 && before.length > 0, `${c.name}: the eyes are open away from blinks (largest blink weight ${openMax.toFixed(3)} over ${openRows.length} times)`);

    // aa against the schedule's jaw curve.
    const curve = s.jaw_open;
    const expected = [], got = [];
    for (const row of rows.slice(0, grid.length)) {
      const i = Math.min(curve.values.length - 1, Math.max(0, Math.round((row.t - curve.start_s) / curve.step_s)));
      expected.push(curve.values[i]);
      got.push(row.expressions.aa);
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
    check(corr > 0.6 && Math.max(...got) > 0.3, `${c.name}: aa follows the schedule's jaw curve (correlation ${corr.toFixed(3)}, peak ${Math.max(...got).toFixed(2)})`);

    if (c.faceMorphs.length) {
      check(new Set(c.morphKeys.map((k) => k.name)).size === c.faceMorphs.length, `${c.name}: the avatar has the morphs ${c.faceMorphs.join(' ')}`);
      let worstW = 0, worstWAt = '', peak = 0;
      for (const row of rows)
        for (const { name, key } of c.morphKeys) {
          const a = row.morphs[key], b = row.baked.morphs[key];
          if (a === undefined || b === undefined) { worstW = Infinity; worstWAt = `${name} missing`; continue; }
          peak = Math.max(peak, b);
          if (Math.abs(a - b) > worstW) { worstW = Math.abs(a - b); worstWAt = `${name} at ${row.t.toFixed(2)} s`; }
        }
      check(worstW < 0.05 && peak > 0.5, `${c.name}: the mouth and lid morphs the expressions drive agree with the .glb's (${c.morphKeys.length} morphs, worst ${worstW.toFixed(3)}, ${worstWAt})`);
    }
    const yawSpread = Math.max(...rows.map((row) => Math.abs(row.yaw))) + Math.max(...rows.map((row) => Math.abs(row.pitch)));
    check(yawSpread > 0.5, `${c.name}: the look-at moves (largest |yaw| + |pitch| ${yawSpread.toFixed(2)} deg)`);
  }
  check(cases.some((c) => c.ready), 'at least one avatar was checked');
  check(problems.length === 0, 'no console errors or warnings: ' + problems.join(' | '));
  check(outside.length === 0, 'no request outside the test page: ' + outside.join(' '));
} catch (err) {
  checks.fail(err);
} finally {
  if (browser) await browser.close();
}
checks.exit('ok: three-vrm-animation plays the .vrma on the VRM avatars');
