// The web player (examples/web) in Debian's headless Chromium (WebGL2 on
// SwiftShader), loading from the throttled demo server (examples/web/server.mjs):
//   - the first frame is drawn before the server has sent the file's last byte;
//   - the GPU's reconstruction (read back by transform feedback) equals the
//     CPU decoder's positions (js/dist, in Node) within 1e-5 of the bounding
//     box diagonal, 1000x below the codec's error at its defaults;
//   - the canvas is not blank, and differs between frames;
//   - a corrupted, a truncated and a missing file each show an error on the
//     page, within a timeout, and the page stays responsive;
//   - speed and loop work (without loop it stops on the last frame);
//   - a dropped file plays (drag and drop);
//   - the three.js example (patched MeshStandardMaterial) plays the file.
// Screenshots go to build/browser/ (test artefacts).
import assert from 'node:assert/strict';
import { after, before, test } from 'node:test';
import { mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { performance } from 'node:perf_hooks';
import { deflateSync } from 'node:zlib';
import { existsSync } from 'node:fs';
import { ARTEFACTS, NODE_MODULES, SHARED, chunks, crc32, encode, launch, missing, read, testAnimation } from './helpers.mjs';
import { startServer } from '../../examples/web/server.mjs';
import { createDecoder } from '../../js/dist/index.mjs';

const skip = missing() || false;
const DATA = join(ARTEFACTS, 'data');
const TIMEOUT = 60000;
let browser = null, server = null, anim = null, bytes = null, kbits = 0, single = null, singleBytes = null;

before(async () => {
  if (skip) return;
  mkdirSync(DATA, { recursive: true });
  anim = testAnimation(DATA);
  bytes = read(anim.file);
  // damaged copies: one byte flipped in the second segment's payload (its
  // CRC no longer matches), and the file cut in the middle of a segment
  const segs = chunks(bytes).filter((c) => c.tag === 'SEGM');
  assert.ok(segs.length >= 3, 'the test animation has several segments');
  const bad = bytes.slice();
  bad[(segs[1].start + segs[1].end) >> 1] ^= 0x5a;
  writeFileSync(join(DATA, 'corrupted.dmc'), bad);
  writeFileSync(join(DATA, 'truncated.dmc'), bytes.subarray(0, (segs[2].start + segs[2].end) >> 1));
  // the same animation as the encoder's default makes it: one segment, in a SEGM and PART chunks
  single = testAnimation(DATA, []);
  singleBytes = read(single.file);
  // the data arrives in about 3 s; the page and the package are not throttled
  kbits = Math.ceil(bytes.length * 8 / 3000);
  server = await startServer({ mounts: [['/data/', DATA]], throttle: kbits, throttlePrefix: '/data/' });
  browser = await launch();
});

after(async () => {
  if (browser) await browser.close();
  if (server) await server.close();
});

async function open(query) {
  const page = await browser.newPage({ viewport: { width: 960, height: 640 } });
  const log = [];
  page.on('console', (m) => log.push({ at: performance.now(), text: m.text() }));
  page.on('pageerror', (e) => log.push({ at: performance.now(), text: 'pageerror ' + e.message }));
  await page.goto(server.url + query, { timeout: 20000 });
  return { page, log };
}

function served(path) {
  return new Promise((resolve) => {
    const on = (e) => { if (e.path === path) { server.events.off('served', on); resolve(e); } };
    server.events.on('served', on);
  });
}

// The canvas now: the fraction of its pixels unlike the background, and the
// fraction that differs from the previous call's (kept in the page)
async function canvasPixels(page) {
  return page.evaluate(() => {
    const c = document.getElementById('view');
    const ctx = Object.assign(document.createElement('canvas'), { width: c.width, height: c.height }).getContext('2d');
    ctx.drawImage(c, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data, prev = window.testShot;
    let lit = 0, changed = 0;
    for (let i = 0; i < d.length; i += 4) {
      if (Math.abs(d[i] - 28) + Math.abs(d[i + 1] - 31) + Math.abs(d[i + 2] - 36) > 24) lit++;
      if (prev && prev.length === d.length && Math.abs(d[i] - prev[i]) + Math.abs(d[i + 1] - prev[i + 1]) > 16) changed++;
    }
    window.testShot = d;
    return { lit: lit / (d.length / 4), changed: prev ? changed / (d.length / 4) : null };
  });
}

test('the first frame is drawn before the last byte has been served', { skip, timeout: TIMEOUT }, async (t) => {
  const lastByte = served('/data/' + anim.name + '.dmc');
  const { page, log } = await open('?src=data/' + anim.name + '.dmc');
  const last = await lastByte;
  await page.waitForFunction(() => window.dmcPlayer && window.dmcPlayer.state.complete, null, { timeout: 20000 });
  const first = log.find((l) => l.text.startsWith('dmc:first-frame'));
  assert.ok(first, 'the page reported its first frame');
  const state = await page.evaluate(() => ({ ...window.dmcPlayer.state, animation: null }));
  t.diagnostic(`${anim.name}: ${bytes.length} bytes at ${kbits} kbit/s; first frame ${state.firstFrame.ms.toFixed(0)} ms ` +
               `after ${state.firstFrame.bytes} bytes; last byte sent ${(last.endMs - first.at).toFixed(0)} ms after it`);
  assert.equal(last.bytes, bytes.length);
  assert.ok(first.at < last.endMs, 'first frame (seen by the test) before the server wrote the last byte');
  assert.ok(state.firstFrame.bytes < bytes.length, 'the page had part of the file only when it drew');
  assert.equal(state.error, null);
  await page.screenshot({ path: join(ARTEFACTS, 'player.png') });
  await page.close();
});

test('one default segment: a preview after at most 15% of the bytes, refined in place to the full decode', { skip, timeout: TIMEOUT }, async (t) => {
  const list = chunks(singleBytes);
  assert.equal(list.filter((c) => c.tag === 'SEGM').length, 1, 'one segment');
  assert.ok(list.filter((c) => c.tag === 'PART').length >= 3, 'its basis vectors in several PART chunks');
  // a link slow enough that the page's own start (the wasm's compilation,
  // the first request) is done within the first 15%: the whole file in 8 s
  const slow = await startServer({ mounts: [['/data/', DATA]], throttle: Math.ceil(singleBytes.length * 8 / 8000),
                                   throttlePrefix: '/data/' });
  const page = await browser.newPage({ viewport: { width: 960, height: 640 } });
  const log = [];
  page.on('pageerror', (e) => log.push({ text: 'pageerror ' + e.message }));
  await page.goto(slow.url + '?src=data/' + single.name + '.dmc&autoplay=0', { timeout: 20000 });
  // the stats while it refines, then once complete
  await page.waitForFunction(() => window.dmcPlayer && window.dmcPlayer.state.firstFrame, null, { timeout: 20000 });
  const early = await page.evaluate(() => document.getElementById('s-basis').textContent);
  await page.waitForFunction(() => window.dmcPlayer.state.complete, null, { timeout: 30000 });
  const state = await page.evaluate(() => ({ ...window.dmcPlayer.state, animation: null, segments: null }));
  const late = await page.evaluate(() => document.getElementById('s-basis').textContent);
  const share = state.firstFrame.bytes / singleBytes.length;
  t.diagnostic(`${single.name}, one segment: ${singleBytes.length} bytes; first frame after ${state.firstFrame.bytes} ` +
               `(${(100 * share).toFixed(1)}%); basis vectors "${early}", then "${late}"`);
  assert.ok(share <= 0.15, 'the first frame after at most 15% of the file');
  assert.match(early, /^\d+ of \d+ \(refining\)$/);
  const cpu = (await createDecoder()).decode(singleBytes);
  assert.equal(late, String(cpu.segments[0].basisCount));
  // the refined textures are the complete segment's
  for (const f of [0, cpu.frameCount - 1]) {
    const want = cpu.positionsAt(f), got = await page.evaluate((frame) => window.dmcPlayer.readPositions(frame), f);
    let err = 0;
    for (let i = 0; i < want.length; i++) err = Math.max(err, Math.abs(got[i] - want[i]));
    assert.ok(err <= 1e-5, `frame ${f}: GPU and CPU differ by ${err}`);
  }
  assert.equal(state.error, null);
  assert.ok(!log.some((l) => l.text.startsWith('pageerror')));
  await page.close();
  await slow.close();
});

test('the GPU reconstruction equals the CPU decode', { skip, timeout: TIMEOUT }, async (t) => {
  const { page } = await open('?src=data/' + anim.name + '.dmc&autoplay=0');
  await page.waitForFunction(() => window.dmcPlayer && window.dmcPlayer.state.complete, null, { timeout: 20000 });
  const cpu = (await createDecoder()).decode(bytes);
  const frames = new Set([0, cpu.frameCount >> 1, cpu.frameCount - 1]);
  for (const s of cpu.segments) frames.add(s.firstFrame).add(s.firstFrame + s.frameCount - 1);
  let worst = 0, diag = 0;
  for (const f of frames) {
    const want = cpu.positionsAt(f);
    const got = await page.evaluate((frame) => window.dmcPlayer.readPositions(frame), f);
    assert.equal(got.length, want.length, 'frame ' + f + ': one position per vertex');
    const min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
    let err = 0;
    for (let i = 0; i < want.length; i++) {
      const a = i % 3;
      min[a] = Math.min(min[a], want[i]);
      max[a] = Math.max(max[a], want[i]);
      err = Math.max(err, Math.abs(got[i] - want[i]));
    }
    const d = Math.hypot(max[0] - min[0], max[1] - min[1], max[2] - min[2]);
    assert.ok(d > 0, 'frame ' + f + ' is not degenerate');
    assert.ok(err <= 1e-5 * d, `frame ${f}: GPU and CPU differ by ${err} (diagonal ${d})`);
    if (err / d > worst) { worst = err / d; diag = d; }
  }
  t.diagnostic(`${frames.size} frames of ${cpu.vertexCount} vertices: largest difference ${(worst * diag).toExponential(2)} = ` +
               `${worst.toExponential(2)} of the diagonal`);
  cpu.dispose();
  await page.close();
});

test('smooth shading: the drawn frame has unit vertex normals, those of the CPU decode; ?shading=flat keeps face normals', { skip, timeout: TIMEOUT }, async () => {
  const { page } = await open('?src=data/' + anim.name + '.dmc&autoplay=0');
  await page.waitForFunction(() => window.dmcPlayer.state.complete && window.dmcPlayer.state.framesDrawn > 0, null, { timeout: 30000 });
  const got = await page.evaluate(() => {
    const s = window.dmcPlayer.state;
    return { frame: s.frame, normalsFrame: s.normalsFrame, normals: Array.from(s.normals || []) };
  });
  assert.equal(got.normalsFrame, got.frame);
  // the same normals from the Node decoder's positions of that frame
  const a = (await createDecoder()).decode(bytes);
  const p = a.positionsAt(got.frame), tri = a.indices, n = new Float64Array(p.length);
  for (let i = 0; i < tri.length; i += 3) {
    const [x, y, z] = [tri[i] * 3, tri[i + 1] * 3, tri[i + 2] * 3];
    const u = [p[y] - p[x], p[y + 1] - p[x + 1], p[y + 2] - p[x + 2]], w = [p[z] - p[x], p[z + 1] - p[x + 1], p[z + 2] - p[x + 2]];
    const c = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]];
    for (const k of [x, y, z]) for (let d = 0; d < 3; d++) n[k + d] += c[d];
  }
  let worst = 0;
  for (let k = 0; k < n.length; k += 3) {
    const l = Math.hypot(n[k], n[k + 1], n[k + 2]);
    if (!l) continue;
    for (let d = 0; d < 3; d++) worst = Math.max(worst, Math.abs(n[k + d] / l - got.normals[k + d]));
  }
  assert.ok(worst < 1e-3, `the player's normals are ${worst} from the CPU decode's`);
  a.dispose();
  await page.close();
  const flat = await open('?src=data/' + anim.name + '.dmc&autoplay=0&shading=flat');
  await flat.page.waitForFunction(() => window.dmcPlayer.state.framesDrawn > 0, null, { timeout: 30000 });
  assert.equal(await flat.page.evaluate(() => window.dmcPlayer.state.normalsFrame), -1);
  await flat.page.close();
});

// A solid-colour RGB PNG (zlib from Node; PNG's chunk CRC is the same CRC-32).
function png(width, height, rgb) {
  const chunk = (type, data) => {
    const b = Buffer.alloc(12 + data.length);
    b.writeUInt32BE(data.length, 0);
    b.write(type, 4, 'ascii');
    data.copy(b, 8);
    b.writeUInt32BE(crc32(b.subarray(4, 8 + data.length)), 8 + data.length);
    return b;
  };
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0);
  ihdr.writeUInt32BE(height, 4);
  ihdr.set([8, 2, 0, 0, 0], 8);
  const raw = Buffer.alloc((width * 3 + 1) * height);
  for (let y = 0; y < height; y++)
    for (let x = 0; x < width; x++) raw.set(rgb, y * (width * 3 + 1) + 1 + x * 3);
  return Buffer.concat([Buffer.from([137, 80, 78, 71, 13, 10, 26, 10]), chunk('IHDR', ihdr), chunk('IDAT', deflateSync(raw)), chunk('IEND', Buffer.alloc(0))]);
}

const fox = join(SHARED, 'gltf', 'Fox.glb');
test('a file made from glTF plays textured with ?texture=URL, through its vertex map', { skip: skip || (!existsSync(fox) && 'no ../shared/data/gltf/Fox.glb'), timeout: TIMEOUT }, async () => {
  encode(fox, DATA, 'fox', ['--clip', 'Walk']);
  writeFileSync(join(DATA, 'green.png'), png(16, 16, [40, 200, 60]));
  const colour = async (query) => {
    const { page, log } = await open('?src=data/fox.dmc&autoplay=0' + query);
    await page.waitForFunction((t) => window.dmcPlayer.state.complete && window.dmcPlayer.state.framesDrawn > 0 &&
                               (!t || window.dmcPlayer.state.textured), query.includes('texture'), { timeout: 30000 });
    await page.evaluate(() => window.dmcPlayer.seek(0));
    const c = await page.evaluate(() => {
      const v = document.getElementById('view');
      const ctx = Object.assign(document.createElement('canvas'), { width: v.width, height: v.height }).getContext('2d');
      ctx.drawImage(v, 0, 0);
      const d = ctx.getImageData(0, 0, v.width, v.height).data;
      let n = 0, r = 0, g = 0, b = 0;
      for (let i = 0; i < d.length; i += 4)
        if (Math.abs(d[i] - 28) + Math.abs(d[i + 1] - 31) + Math.abs(d[i + 2] - 36) > 24) { n++; r += d[i]; g += d[i + 1]; b += d[i + 2]; }
      return { n, r: r / n, g: g / n, b: b / n };
    });
    assert.ok(!log.some((l) => /pageerror|WebGL|error/i.test(l.text)), log.map((l) => l.text).join(' | '));
    await page.close();
    return c;
  };
  const plain = await colour(''), textured = await colour('&texture=data/green.png');
  assert.ok(plain.n > 1000 && textured.n > 1000, `the fox covers ${plain.n} and ${textured.n} pixels`);
  assert.ok(plain.r > plain.g, `untextured, the fox is the player's orange: ${JSON.stringify(plain)}`);
  assert.ok(textured.g > 1.5 * textured.r && textured.g > 1.5 * textured.b, `textured, the fox is green: ${JSON.stringify(textured)}`);
});

test('the canvas is not blank, changes from frame to frame, follows the scrubber and the camera', { skip, timeout: TIMEOUT }, async () => {
  const { page } = await open('?src=data/' + anim.name + '.dmc&autoplay=0');
  await page.waitForFunction(() => window.dmcPlayer && window.dmcPlayer.state.complete, null, { timeout: 20000 });
  const n = await page.evaluate(() => window.dmcPlayer.state.animation.frameCount);
  for (const f of [0, n >> 2, n >> 1]) {
    await page.evaluate((frame) => window.dmcPlayer.seek(frame), f);
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    assert.equal(await page.evaluate(() => window.dmcPlayer.state.frame), f);
    const px = await canvasPixels(page);
    assert.ok(px.lit > 0.01, `frame ${f}: ${(100 * px.lit).toFixed(2)} % of the canvas shows the mesh`);
    if (f > 0) assert.ok(px.changed > 0.002, `frame ${f} differs from the previous shot in ${(100 * px.changed).toFixed(2)} % of the pixels`);
    await page.screenshot({ path: join(ARTEFACTS, `frame-${f}.png`) });
  }
  // the scrubber seeks, a drag on the canvas turns the camera
  await page.locator('#scrubber').fill(String(n >> 3));
  await page.waitForFunction((f) => window.dmcPlayer.state.frame === f, n >> 3, { timeout: 10000 });
  await canvasPixels(page);
  const box = await page.locator('#view').boundingBox();
  await page.mouse.move(box.x + box.width / 2, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + box.width / 2 + 150, box.y + box.height / 2 + 30, { steps: 5 });
  await page.mouse.up();
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const turned = await canvasPixels(page);
  assert.equal(await page.evaluate(() => window.dmcPlayer.state.frame), n >> 3, 'dragging does not move the frame');
  assert.ok(turned.changed > 0.002, `the drag changed ${(100 * turned.changed).toFixed(2)} % of the pixels`);
  // playing moves it on by itself
  const before = await page.evaluate(() => window.dmcPlayer.state.frame);
  await page.evaluate(() => window.dmcPlayer.play());
  await page.waitForFunction((f0) => window.dmcPlayer.state.frame !== f0, before, { timeout: 10000 });
  await page.close();
});

test('speed and loop: without loop playback stops at the last frame, Play starts over', { skip, timeout: TIMEOUT }, async () => {
  const { page } = await open('?src=data/' + anim.name + '.dmc&autoplay=0');
  await page.waitForFunction(() => window.dmcPlayer && window.dmcPlayer.state.complete, null, { timeout: 20000 });
  const n = await page.evaluate(() => window.dmcPlayer.state.animation.frameCount);
  await page.selectOption('#speed', '4');
  await page.uncheck('#loop');
  assert.deepEqual(await page.evaluate(() => [window.dmcPlayer.state.speed, window.dmcPlayer.state.loop]), [4, false]);
  await page.evaluate((f) => window.dmcPlayer.seek(f), n - 30);
  await page.click('#play');
  await page.waitForFunction(() => !window.dmcPlayer.state.playing, null, { timeout: 15000 });
  assert.equal(await page.evaluate(() => window.dmcPlayer.state.frame), n - 1, 'stopped on the last frame');
  assert.equal(await page.textContent('#play'), 'Play');
  // Play again from the end starts over (no timing asserted: the machine's load decides it)
  await page.click('#play');
  await page.waitForFunction((last) => window.dmcPlayer.state.frame < last, n - 1, { timeout: 15000 });
  await page.close();
});

for (const [file, want] of [['corrupted.dmc', /DMC_ERROR_\w+/], ['truncated.dmc', /DMC_ERROR_TRUNCATED/],
                            ['missing.dmc', /HTTP 404/]]) {
  test(`${file}: an error on the page, nothing hangs`, { skip, timeout: TIMEOUT }, async (t) => {
    const { page, log } = await open('?src=data/' + file);
    await page.waitForSelector('#error:not([hidden])', { timeout: 20000 });
    const text = await page.textContent('#error');
    t.diagnostic(text.replace(/\n/g, ' | '));
    assert.match(text, want);
    assert.ok(text.includes(file), 'names the file');
    assert.ok(!log.some((l) => l.text.startsWith('pageerror')), 'no uncaught exception');
    // still responsive: the UI answers and the state says what happened
    const state = await page.evaluate(() => ({ error: window.dmcPlayer.state.error, complete: window.dmcPlayer.state.complete }));
    assert.equal(state.complete, false);
    assert.match(state.error, want);
    await page.screenshot({ path: join(ARTEFACTS, 'error-' + file.replace('.dmc', '') + '.png') });
    await page.close();
  });
}

test('at 600 px the canvas keeps the width and the drop hint reads as written', { skip, timeout: TIMEOUT }, async () => {
  const page = await browser.newPage({ viewport: { width: 600, height: 800 } });
  await page.goto(server.url, { timeout: 20000 });
  assert.equal(await page.innerText('#drop'), 'Drop a .dmc file here, or open ?src=URL');
  const canvas = await page.evaluate(() => document.getElementById('view').getBoundingClientRect().width);
  assert.ok(canvas >= 580, `the canvas is ${canvas} px wide in a 600 px window`);
  await page.close();
});

test('a dropped file plays', { skip, timeout: TIMEOUT }, async () => {
  const { page } = await open('');
  assert.equal(await page.isVisible('#drop'), true, 'without ?src the page asks for a file');
  await page.evaluate(async (url) => {
    const blob = await (await fetch(url)).blob();
    const dt = new DataTransfer();
    dt.items.add(new File([blob], 'dropped.dmc'));
    document.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
  }, 'data/' + anim.name + '.dmc');
  await page.waitForFunction(() => window.dmcPlayer.state.complete && window.dmcPlayer.state.framesDrawn > 0, null, { timeout: 20000 });
  assert.equal(await page.textContent('#source'), 'dropped.dmc');
  assert.equal(await page.evaluate(() => window.dmcPlayer.state.totalBytes), bytes.length);
  // the stats say what the segments cost: the note shows for more than one
  const a = (await createDecoder()).decode(bytes);
  assert.ok(a.segmentCount > 1, 'the test file has several segments');
  assert.equal(await page.textContent('#s-segments'),
               `${a.segmentCount} / ${a.segmentCount} (${Math.ceil(a.frameCount / a.segmentCount)} frames each)`);
  assert.equal(await page.isVisible('#segment-note'), true);
  a.dispose();
  await page.close();
});

test("js/README.md's module worker (examples/web/worker.mjs) gets the message posted right after new Worker() and every segment", { skip, timeout: TIMEOUT }, async () => {
  const { page, log } = await open('worker.html?src=data/' + anim.name + '.dmc');
  await page.waitForFunction(() => window.dmcWorker.done || window.dmcWorker.error, null, { timeout: 20000 });
  const state = await page.evaluate(() => window.dmcWorker);
  assert.equal(state.error, null, log.map((l) => l.text).join(' | '));
  const a = (await createDecoder()).decode(bytes);
  assert.equal(state.triangles, a.triangleCount);
  assert.deepEqual(state.segments.map((s) => s.index), [...Array(a.segmentCount).keys()]);
  assert.equal(state.segments.reduce((n, s) => n + s.frames, 0), a.frameCount);
  a.dispose();
  await page.close();
});

test('without three.js installed, the three.js and glTF pages say so instead of staying blank', { skip, timeout: TIMEOUT }, async () => {
  for (const file of ['three.html', 'gltf.html']) {
    const page = await browser.newPage({ viewport: { width: 960, height: 640 } });
    await page.route('**/vendor/**', (route) => route.fulfill({ status: 404, body: 'not found' }));
    await page.goto(server.url + file + '?src=data/' + anim.name + '.dmc', { timeout: 20000 });
    await page.waitForFunction(() => document.getElementById('info').className === 'error', null, { timeout: 10000 });
    const text = await page.textContent('#info');
    assert.match(text, /^This page needs three\.js, which is not installed here \(.*\)\.\nRun `make web-npm`/, file + ': ' + text);
    await page.close();
  }
});

test('the three.js example plays it with its patched material', { skip: skip || (!existsSync(join(NODE_MODULES, 'three')) && 'three is not in build/node'), timeout: TIMEOUT }, async () => {
  const { page, log } = await open('three.html?src=data/' + anim.name + '.dmc');
  await page.waitForFunction(() => window.dmcThree && (window.dmcThree.error || (window.dmcThree.complete && window.dmcThree.framesDrawn > 2)),
                             null, { timeout: 30000 });
  assert.equal(await page.evaluate(() => window.dmcThree.error), null);
  assert.ok(!log.some((l) => /pageerror|THREE\.WebGLProgram|ERROR/.test(l.text)), 'no shader or page error: ' + log.map((l) => l.text).join(' | '));
  const shots = [];
  for (let k = 0; k < 2; k++) {
    const f0 = await page.evaluate(() => window.dmcThree.frame);
    await page.waitForFunction((f) => window.dmcThree.frame !== f, f0, { timeout: 10000 });
    const px = await page.evaluate(() => {
      const c = document.querySelector('canvas');
      const ctx = Object.assign(document.createElement('canvas'), { width: c.width, height: c.height }).getContext('2d');
      ctx.drawImage(c, 0, 0);
      const d = ctx.getImageData(0, 0, c.width, c.height).data;
      let lit = 0, sum = 0;
      for (let i = 0; i < d.length; i += 4) {
        if (Math.abs(d[i] - 28) + Math.abs(d[i + 1] - 31) + Math.abs(d[i + 2] - 36) > 24) lit++;
        sum = (sum * 31 + d[i] + d[i + 1]) >>> 0;
      }
      return { lit: lit / (d.length / 4), sum };
    });
    assert.ok(px.lit > 0.01, `${(100 * px.lit).toFixed(2)} % of the canvas shows the mesh`);
    shots.push(px.sum);
  }
  assert.notEqual(shots[0], shots[1], 'the picture changes as it plays');
  await page.screenshot({ path: join(ARTEFACTS, 'three.png') });
  await page.close();
});
