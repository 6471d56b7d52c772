// compare.mjs - dmc against the codecs in use today (tests/bench/peers.mjs),
// in one run, on every input of tests/bench/inputs.txt; the peer comparison
// of `make bench` (tests/bench/run.sh calls it).
//
//   node tests/bench/compare.mjs [--quick] [--write-docs] [--inputs FILE] [--render] [--resume]
//
// --resume: keep the points an interrupted run measured (decode times are
// measured again at the end in any case). --only A,B: those inputs only;
// --modes M,M and --no-peers: only those dmc modes (none: --modes ''),
// no peers; --points-only: measure and keep the points, no report (then several
// processes can share the inputs, and one --resume run reports).
// --render: no measuring; tables, plots and docs again from the last run's
// build/bench/{full,quick}/results.json.
// For every input: dmc Laplacian and Coddyc optimised for STED at target
// rates (dmcenc --bpfv X --mode M, the optimiser of --rd-curve), gltfpack,
// Draco and naive at their settings; for every point bytes, bpfv, STED and KG
// (dmcmetric on the decoded PC2), encode time, decode time (dmc: native
// decode_time and the wasm package in Node; peers: their decoders in Node).
// Writes build/bench/peers.csv, the plots and a Markdown section; a full run
// puts them into docs/BENCHMARKS.md (between <!-- bench:peers begin/end -->)
// and docs/bench/*.svg, --quick (pcow, fewer points) into build/bench/quick/
// unless --write-docs.
import { execFileSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import { existsSync, mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import { cpus as osCpus } from 'node:os';
import { performance } from 'node:perf_hooks';
import { readPC2, writePC2, readObjTriangles } from './anim_io.mjs';
import * as peers from './peers.mjs';
import { svgPlot } from './svgplot.mjs';
import { rateAt } from './rd.mjs';

const args = process.argv.slice(2);
const quick = args.includes('--quick') || process.env.QUICK === '1';
const writeDocs = !quick || args.includes('--write-docs');
const arg = (name, def) => (args.indexOf(name) >= 0 ? args[args.indexOf(name) + 1] : def);
const OUT = process.env.OUT || 'build/release';
const SHARED = process.env.DMC_SHARED_DATA || '../shared/data';
const BENCH = 'build/bench';
const WORK = `${BENCH}/${quick ? 'quick' : 'full'}`;
const DOC = 'docs/BENCHMARKS.md';
const PLOTS = writeDocs ? 'docs/bench' : `${BENCH}/quick`;
mkdirSync(WORK, { recursive: true });
mkdirSync(PLOTS, { recursive: true });

// The settings: dmc target rates over 0.25-4 bpfv, the peers' quantisations.
const S = quick
  ? { dmc: [0.5, 1], gltfpack: [10, 12, 14], draco: [8, 10, 12, 14], naive: [8, 10, 12, 14, 16], encRuns: 1, decRuns: 2, t3Runs: 1 }
  : { dmc: [0.25, 0.5, 1, 2, 4], gltfpack: [10, 12, 14, 16], draco: [8, 9, 10, 11, 12, 13, 14],
      naive: [8, 9, 10, 11, 12, 13, 14, 15, 16], encRuns: 2, decRuns: 5, t3Runs: 3 };
const STED_TARGETS = [0.01, 0.02, 0.04];
// dmc is also optimised for these STED targets directly (dmcenc --sted X), so
// its curves reach them; the STED 0.02 points give the paper's table 3
const DMC_STED = quick ? [0.02] : STED_TARGETS;

// A glTF animation (inputs.txt: "name file.glb [clip]") is baked and welded
// by dmcenc --convert --weld into WORK/name.pc2 and an OBJ of its first
// frame: every codec then gets the vertices dmc codes.
function gltfInput(name, file, clip) {
  const pc2 = `${WORK}/${name}.pc2`, dir = `${WORK}/${name}-obj`;
  const c = clip && clip !== 'quick' ? ['--clip', clip] : [];
  mkdirSync(dir, { recursive: true });
  if (!existsSync(pc2)) execFileSync(`${OUT}/bin/dmcenc`, [file, ...c, '--convert', '--weld', '-o', pc2, '-q']);
  if (!existsSync(`${dir}/f_0000.obj`))
    execFileSync(`${OUT}/bin/dmcenc`, [file, ...c, '--convert', '--weld', '-o', `${dir}/f_%04d.obj`, '-q']);
  return { anim: pc2, mesh: `${dir}/f_0000.obj` };
}

// inputs.txt: "name animation mesh" per line ('#' comments); paths relative
// to the shared data folder unless absolute. The peers read PC2 + OBJ.
function inputs() {
  const file = arg('--inputs', 'tests/bench/inputs.txt');
  const list = readFileSync(file, 'utf8').split('\n').map((l) => l.replace(/#.*/, '').trim()).filter(Boolean)
    .map((l) => {
      const [name, anim, mesh, flag] = l.split(/\s+/);
      const p = (x) => (x.startsWith('/') ? x : `${SHARED}/${x}`);
      if (/\.(glb|gltf)$/.test(anim)) return { name, ...gltfInput(name, p(anim), mesh), quick: flag === 'quick', gltf: p(anim) };
      return { name, anim: p(anim), mesh: p(mesh), quick: flag === 'quick' };
    });
  const only = arg('--only', null);
  return only ? list.filter((i) => only.split(',').includes(i.name)) : quick ? list.filter((i) => i.quick) : list;
}

const run = (cmd, a, opts = {}) => execFileSync(cmd, a, { encoding: 'utf8', maxBuffer: 1 << 28, ...opts });
const lastJson = (s) => JSON.parse(s.trim().split('\n').filter((l) => l.startsWith('{')).pop());
const bin = (t) => `${OUT}/bin/${t}`;

function metric(input, decodedPc2) {
  const m = lastJson(run(bin('dmcmetric'), [input.anim, decodedPc2, '--mesh', input.mesh, '--json']));
  return { sted: m.sted, kg: m.kg };
}

// ---- dmc ------------------------------------------------------------------

function dmcParams(j) {
  return ['-b', String(j.basis), '-k', String(j.k), '--qb', String(j.qb)];
}

// one optimised point: the optimiser picks k, QB, B; the file is then encoded
// again at those (printed, so reproducible) parameters, once as is (size,
// decode times) and once with --keep-order (the same coding plus the PERM
// chunk, so that dmcdec writes the input's vertex order for dmcmetric)
function dmcPoint(input, mode, kind, target) {
  const tag = `${input.name}-${mode}-${kind}${target}`;
  const cached = fromCache(tag);
  if (cached) return cached;
  const t0 = performance.now();
  const opt = lastJson(run(bin('dmcenc'), [input.anim, '--mesh', input.mesh, '--reorder', `--${kind}`, String(target), '--mode', mode,
    '-o', `${WORK}/${tag}-opt.dmc`, '--json', '-q', '--no-progress']));
  const searchS = (performance.now() - t0) / 1e3;
  return toCache(tag, dmcFixed(input, mode, opt, tag, searchS, kind === 'sted' ? S.t3Runs : S.encRuns, kind === 'sted' ? `STED ${target}` : `${target} bpfv`));
}

// --resume: points measured by an interrupted run (WORK/TAG.json) are kept
function fromCache(tag) {
  const f = `${WORK}/${tag}.json`;
  if (!args.includes('--resume') || !existsSync(f)) return null;
  log(`  (${tag}: from the interrupted run)`);
  return JSON.parse(readFileSync(f, 'utf8'));
}

function toCache(tag, value) {
  writeFileSync(`${WORK}/${tag}.json`, JSON.stringify(value));
  return value;
}

function dmcFixed(input, mode, opt, tag, searchS, runs, setting) {
  const file = `${WORK}/${tag}.dmc`;
  let j = null, encodeMs = Infinity, libDecodeMs = Infinity;
  for (let r = 0; r < runs; r++) {
    j = lastJson(run(bin('dmcenc'), [input.anim, '--mesh', input.mesh, ...dmcParams(opt), '--mode', mode, '--reorder', '-o', file, '--json', '-v']));
    encodeMs = Math.min(encodeMs, j.encode_ms);
    libDecodeMs = Math.min(libDecodeMs, j.decode_ms);
  }
  run(bin('dmcenc'), [input.anim, '--mesh', input.mesh, ...dmcParams(opt), '--mode', mode, '--keep-order', '-o', `${WORK}/${tag}-ko.dmc`, '-q']);
  run(bin('dmcdec'), [`${WORK}/${tag}-ko.dmc`, '-o', `${WORK}/${tag}.pc2`, '-q']);
  const m = metric(input, `${WORK}/${tag}.pc2`);
  // dmcmetric on the --keep-order file must agree with dmcenc's own
  // measurement of the file without it: same coding, only the PERM chunk added
  if (Math.abs(m.sted - j.sted) > 1e-6 * j.sted)
    throw new Error(`${tag}: dmcmetric says STED ${m.sted}, dmcenc -v ${j.sted}: the --keep-order file decodes differently`);
  return {
    sequence: input.name, V: j.vertices, F: j.frames, codec: `dmc ${mode}`, setting, params: dmcParams(opt).join(' '),
    bytes: j.bytes, bpfv: (j.bytes * 8) / (j.vertices * j.frames), sted: m.sted, kg: m.kg, encode_ms: encodeMs,
    lib_decode_ms: libDecodeMs, search_s: searchS, file,
  };
}

// native (decode_time) and wasm (js/dist in Node) decode times of every dmc
// file: bytes to float positions of every frame, best of N; both must give
// the same bits
async function dmcDecodeTimes(points) {
  const files = points.map((p) => p.file);
  const native = new Map();
  for (const line of run(`${OUT}/vectors/decode_time`, ['--runs', String(S.decRuns), ...files]).trim().split('\n')) {
    const [f, , d, fr, sha] = line.split(' ');
    native.set(f, { ms: Number(d) + Number(fr), sha });
  }
  const { createDecoder } = await import(`${process.cwd()}/js/dist/index.mjs`);
  const decoder = await createDecoder();
  for (const p of points) {
    const bytes = readFileSync(p.file);
    let best = Infinity, sha = '';
    for (let k = 0; k < S.decRuns; k++) {
      const t0 = performance.now();
      const a = decoder.decode(bytes);
      const all = new Float32Array(a.vertexCount * 3 * a.frameCount);
      a.allPositions(all);
      best = Math.min(best, performance.now() - t0);
      sha = createHash('sha256').update(new Uint8Array(all.buffer)).digest('hex');
      a.dispose();
    }
    const n = native.get(p.file);
    if (n.sha !== sha) throw new Error(`${p.file}: native and wasm decoders disagree`);
    p.decode_native_ms = n.ms;
    p.decode_node_ms = best;
  }
  return decoder.simd ? 'wasm SIMD' : 'wasm';
}

// ---- peers ----------------------------------------------------------------

async function peerPoints(input) {
  const cached = fromCache(`${input.name}-peers`);
  if (cached) return cached;
  const anim = readPC2(input.anim), tri = readObjTriangles(input.mesh);
  const { vertices: V, frames: F } = anim;
  const out = [];
  const add = (codec, setting, bytes, enc, dec) => {
    const pc2 = `${WORK}/${input.name}-${codec}-${setting}.pc2`;
    writePC2(pc2, V, F, dec.positions);
    const m = metric(input, pc2);
    out.push({ sequence: input.name, V, F, codec, setting, params: '', bytes, bpfv: (bytes * 8) / (V * F), sted: m.sted, kg: m.kg,
      encode_ms: enc.encodeMs, decode_node_ms: dec.decodeMs, decode_native_ms: null, search_s: null });
    log(`  ${codec} ${setting}: ${bytes} bytes, ${((bytes * 8) / (V * F)).toFixed(3)} bpfv, STED ${m.sted.toFixed(5)}`);
  };
  for (const vp of S.gltfpack) {
    const e = await peers.gltfpackEncode(anim, tri, vp, S.encRuns);
    writeFileSync(`${WORK}/${input.name}-gltfpack-vp${vp}.glb`, e.bytes);
    add('gltfpack', `-cc -vp ${vp}`, e.bytes.length, e, await peers.gltfpackDecode(anim, e.bytes, S.decRuns));
  }
  for (const bits of S.draco) {
    const e = await peers.dracoEncode(anim, tri, bits, S.encRuns);
    add('draco', `${bits} bits`, e.bytes, e, await peers.dracoDecode(anim, e.frameBytes, S.decRuns));
  }
  for (const bits of S.naive) {
    const e = peers.naiveEncode(anim, tri, bits, S.encRuns);
    add('naive', `${bits} bits`, e.bytes.length, e, peers.naiveDecode(anim, e.bytes, S.decRuns));
  }
  return toCache(`${input.name}-peers`, out);
}

// The report run times everything again, one thing at a time, so that all
// times in the report come from one run even when the points were measured
// by several processes (--points-only): dmc encode at the points'
// parameters, the peers' encode and decode (their bytes must not change).
async function retime(seqs, points) {
  for (const s of seqs) {
    log(`  timing ${s.name}`);
    for (const p of points.filter((q) => q.sequence === s.name && q.file)) {
      const runs = p.setting.startsWith('STED') ? S.t3Runs : S.encRuns;
      let enc = Infinity, dec = Infinity;
      for (let r = 0; r < runs; r++) {
        const j = lastJson(run(bin('dmcenc'), [s.anim, '--mesh', s.mesh, ...p.params.split(' '), '--mode', p.codec.split(' ')[1], '--reorder', '-o', `${WORK}/retime.dmc`, '--json', '-v']));
        if (j.bytes !== p.bytes) throw new Error(`${p.file}: encoded again to ${j.bytes} bytes, not ${p.bytes}`);
        enc = Math.min(enc, j.encode_ms);
        dec = Math.min(dec, j.decode_ms);
      }
      p.encode_ms = enc;
      p.lib_decode_ms = dec;
    }
    const anim = readPC2(s.anim), tri = readObjTriangles(s.mesh);
    for (const p of points.filter((q) => q.sequence === s.name && !q.file)) {
      const n = Number(p.setting.match(/\d+/)[0]);
      let e, d, bytes;
      if (p.codec === 'gltfpack') {
        e = await peers.gltfpackEncode(anim, tri, n, S.encRuns);
        d = await peers.gltfpackDecode(anim, e.bytes, S.decRuns);
        bytes = e.bytes.length;
      } else if (p.codec === 'draco') {
        e = await peers.dracoEncode(anim, tri, n, S.encRuns);
        d = await peers.dracoDecode(anim, e.frameBytes, S.decRuns);
        bytes = e.bytes;
      } else {
        e = peers.naiveEncode(anim, tri, n, S.encRuns);
        d = peers.naiveDecode(anim, e.bytes, S.decRuns);
        bytes = e.bytes.length;
      }
      if (bytes !== p.bytes) throw new Error(`${s.name} ${p.codec} ${p.setting}: ${bytes} bytes now, ${p.bytes} before`);
      p.encode_ms = e.encodeMs;
      p.decode_node_ms = d.decodeMs;
    }
  }
}

// ---- analysis -------------------------------------------------------------

// the point of a curve closest to STED 0.02 in log distance (for the decode speeds)
const nearest = (points, target) =>
  points.reduce((b, p) => (Math.abs(Math.log(p.sted / target)) < Math.abs(Math.log(b.sted / target)) ? p : b));

const CODECS = ['dmc laplacian', 'dmc coddyc', 'gltfpack', 'draco', 'naive'];
const LABEL = { 'dmc laplacian': 'dmc Laplacian', 'dmc coddyc': 'dmc Coddyc', gltfpack: 'gltfpack', draco: 'Draco', naive: 'naive' };
const f3 = (x) => (x === null || x === undefined ? '-' : x >= 100 ? x.toFixed(0) : x >= 10 ? x.toFixed(1) : x.toFixed(3));
const ms = (x) => (x === null || x === undefined ? '-' : x >= 10 ? x.toFixed(0) : x.toFixed(1));

function log(s) {
  process.stderr.write(`${s}\n`);
}

function csv(points) {
  const cols = ['sequence', 'V', 'F', 'codec', 'setting', 'params', 'bytes', 'bpfv', 'sted', 'kg', 'encode_ms', 'decode_native_ms', 'decode_node_ms', 'search_s'];
  return [cols.join(','), ...points.map((p) => cols.map((c) => (p[c] === null || p[c] === undefined ? '' : typeof p[c] === 'number' ? Number(p[c].toPrecision(7)) : `"${p[c]}"`)).join(','))].join('\n') + '\n';
}

function plots(seqs, points) {
  const refs = [];
  for (const s of seqs) {
    for (const [key, label] of [['sted', 'STED'], ['kg', 'KG']]) {
      const series = CODECS.map((c) => ({ name: LABEL[c], points: points.filter((p) => p.sequence === s.name && p.codec === c).map((p) => [p.bpfv, p[key]]) }))
        .filter((x) => x.points.length);
      const file = `${PLOTS}/${s.name}-${key}.svg`;
      writeFileSync(file, svgPlot({ title: `${s.name}: rate against ${label}`, xLabel: 'bits per frame and vertex (bpfv, log)', yLabel: `${label} (log)`, series }));
      refs.push({ seq: s.name, key, file });
    }
  }
  return refs;
}

const PAPER_T3 = { pcow: [4326, 1602, 4492, 2511], chickenCrossing: [7208, 1610, 7394, 2558], pdance: [3746, 1398, 3962, 2605] };

function markdown({ seqs, points, t3, refs, wasmBuild, env, wallS, dracoConn, resumed }) {
  const o = [];
  o.push(`_Generated by \`make bench${quick ? ' QUICK=1' : ''}\` (tests/bench/compare.mjs) on ${env.date}: ${env.cpu}, ${env.node}; ` +
    `dmc ${env.commit}, gltfpack ${env.gltfpack}, draco3d ${env.draco}, meshoptimizer ${env.meshopt}; ${wallS.toFixed(0)} s. ` +
    (resumed ? 'The rate-distortion points were measured first, by several processes in parallel (`--points-only`, under load; the search times are from then); this report run then timed every encoder and decoder again, one at a time, and checked that each file came out the same size, so all encode and decode times are from this run. ' : 'Every figure below is from this one run. ') +
    `CSV in \`build/bench/peers.csv\`${writeDocs ? ' and docs/bench/peers.csv' : ''}._`, '');
  o.push('How each codec is run (bpfv: the whole file, connectivity included, 8 x bytes / (frames x vertices)):', '');
  o.push(`- **dmc Laplacian / Coddyc**: \`dmcenc --bpfv X --mode M\` (the STED optimiser, as \`--rd-curve\`) at ${S.dmc.join(', ')} bpfv and \`dmcenc --sted X\` at STED ${DMC_STED.join(', ')}, then encoded again at the parameters it found; encode ms = \`dmc_encode\` at those parameters (library, best of ${S.encRuns}), search s = the optimiser's wall time.`);
  o.push(`- **gltfpack** ${env.gltfpack}: the animation as a GLB with frame 0 as base mesh and one morph target per frame, STEP weights (\`tests/bench/pc2_to_morph_glb.mjs\`), packed with \`-cc -vp N\`, N = ${S.gltfpack.join(', ')}; decoded with meshoptimizer's \`MeshoptDecoder\` and dequantised (integer positions, node transform) to base + target f.`);
  o.push(`- **Draco** (draco3d ${env.draco}): every frame a Draco mesh (Edgebreaker, speed 0, positions at ${S.draco[0]}-${S.draco[S.draco.length - 1]} bits over the frame's box). Connectivity counted once: total = size(frame 0) + sum over the other frames of (size(frame) - size(the mesh with positions that quantise to zero but for one vertex)); Draco may number the vertices differently from frame to frame, so the frames are matched back in groups of equal numbering.`);
  o.push(`- **naive**: positions quantised to ${S.naive[0]}-${S.naive[S.naive.length - 1]} bits over the animation's box, frame-to-frame integer differences as zigzag varints, triangles as uint32, gzip -9 (Node zlib).`);
  o.push(`- STED and KG: \`dmcmetric\` on the decoded animation as PC2. gltfpack and Draco renumber vertices; they are matched back by nearest trajectory (\`matchVertices\` in tests/bench/peers.mjs).`);
  o.push(`- Decode ms: compressed bytes to float positions of every frame in memory, best of ${S.decRuns}: dmc native (\`decode_time\`, C) and dmc ${wasmBuild} in Node (js/dist), the peers' decoders in Node (meshoptimizer wasm, draco3d wasm, zlib + JS). Encode ms of the peers: in-process in Node (gltfpack's wasm \`pack\`, draco3d's encoder, JS + zlib), best of ${S.encRuns}.`, '');

  o.push('### Rate at equal STED', '');
  o.push('bpfv each codec needs for the STED in the first column, interpolated on each curve (linear in log-rate against log-STED between the two points that bracket the target; "-" where the curve does not reach it; within 5% beyond its end, its last segment is extended), and in brackets the ratio to dmc Laplacian\'s rate (how many times more the codec needs).', '');
  o.push('| sequence | STED | dmc Laplacian | dmc Coddyc | gltfpack | Draco | naive |', '|---|---|---|---|---|---|---|');
  for (const s of seqs)
    for (const t of STED_TARGETS) {
      const r = CODECS.map((c) => rateAt(points.filter((p) => p.sequence === s.name && p.codec === c), t));
      o.push(`| ${s.name} | ${t} | ${f3(r[0])} | ${r.slice(1).map((x) => (x === null ? '-' : `${f3(x)}${r[0] ? ` (${(x / r[0]).toFixed(x / r[0] >= 10 ? 0 : 2)}x)` : ''}`)).join(' | ')} |`);
    }
  o.push('');

  o.push('### Decode speed', '');
  o.push(`Decode ms of each codec's point nearest STED 0.02 (its bpfv and STED in brackets), and the ratio to dmc Laplacian in Node (${wasmBuild}): above 1, dmc decodes faster.`, '');
  o.push(`| sequence | V x F | dmc Laplacian native | dmc Laplacian ${wasmBuild} | dmc Coddyc ${wasmBuild} | gltfpack (meshopt) | Draco | naive |`, '|---|---|---|---|---|---|---|---|');
  for (const s of seqs) {
    const pick = CODECS.map((c) => {
      const pts = points.filter((p) => p.sequence === s.name && p.codec === c);
      return pts.length ? nearest(pts, 0.02) : null;
    });
    const base = pick[0] && pick[0].decode_node_ms;
    const cell = (p, native) => {
      if (!p) return '-';
      const t = native ? p.decode_native_ms : p.decode_node_ms;
      const ratio = !native && base && p !== pick[0] ? `, ${(t / base).toFixed(2)}x` : '';
      return `${ms(t)} (${f3(p.bpfv)} / ${p.sted.toFixed(4)}${ratio})`;
    };
    o.push(`| ${s.name} | ${s.V} x ${s.F} | ${cell(pick[0], true)} | ${cell(pick[0], false)} | ${cell(pick[1], false)} | ${pick.slice(2).map((p) => cell(p, false)).join(' | ')} |`);
  }
  o.push('');

  o.push('### Encode and decode times at STED 0.02 (the paper\'s table 3)', '');
  o.push(`\`dmcenc --sted 0.02 --mode M\`, then \`dmc_encode\` / \`dmc_decode\` (library, file I/O excluded) at the parameters found, best of ${S.t3Runs}; search = the optimiser's wall time. The paper's figures (Core i7 2.67 GHz, its Table 3; cow there has 2700 vertices) in the last column.`, '');
  o.push('| sequence | V x F | Coddyc encode / decode ms | Laplacian encode / decode ms | Coddyc / Laplacian bpfv at STED | search s (Coddyc / Laplacian) | paper: Coddyc, Laplacian encode / decode ms |', '|---|---|---|---|---|---|---|');
  for (const s of seqs) {
    const c = t3.find((r) => r.sequence === s.name && r.codec === 'dmc coddyc'), l = t3.find((r) => r.sequence === s.name && r.codec === 'dmc laplacian');
    const p = PAPER_T3[s.name];
    o.push(`| ${s.name} | ${s.V} x ${s.F} | ${ms(c.encode_ms)} / ${ms(c.lib_decode_ms)} | ${ms(l.encode_ms)} / ${ms(l.lib_decode_ms)} | ${c.bpfv.toFixed(3)} (${c.sted.toFixed(4)}) / ${l.bpfv.toFixed(3)} (${l.sted.toFixed(4)}) | ${c.search_s.toFixed(0)} / ${l.search_s.toFixed(0)} | ${p ? `${p[0]} / ${p[1]}, ${p[2]} / ${p[3]}` : '-'} |`);
  }
  o.push('');

  if (dracoConn) {
    o.push('### Connectivity', '');
    o.push('Draco\'s connectivity alone (Edgebreaker; the mesh with positions that quantise to zero, 8 bits, so a slight over-estimate), against the CONN chunk of dmc in the Connectivity section above:', '');
    o.push('| sequence | Draco bytes | Draco bits/vertex |', '|---|---|---|');
    for (const s of seqs) o.push(`| ${s.name} | ${dracoConn[s.name]} | ${((dracoConn[s.name] * 8) / s.V).toFixed(2)} |`);
    o.push('');
  }
  o.push('### Rate-distortion plots', '');
  o.push('dmc is optimised for STED; its KG plot shows the same points.', '');
  const rel = (f) => (writeDocs ? f.replace(/^docs\//, '') : f);
  for (const s of seqs) o.push(`![${s.name}, bpfv against STED](${rel(refs.find((r) => r.seq === s.name && r.key === 'sted').file)}) ![${s.name}, bpfv against KG](${rel(refs.find((r) => r.seq === s.name && r.key === 'kg').file)})`, '');

  o.push('### Every point', '', '<details><summary>all points of this run</summary>', '');
  o.push('| sequence | codec | setting | bytes | bpfv | STED | KG | encode ms | decode ms native | decode ms Node |', '|---|---|---|---|---|---|---|---|---|---|');
  for (const p of points)
    o.push(`| ${p.sequence} | ${LABEL[p.codec]} | ${p.params ? `${p.setting}: \`${p.params}\`` : p.setting} | ${p.bytes} | ${f3(p.bpfv)} | ${p.sted.toFixed(4)} | ${p.kg.toFixed(3)} | ${ms(p.encode_ms)} | ${ms(p.decode_native_ms)} | ${ms(p.decode_node_ms)} |`);
  o.push('', '</details>');
  return o.join('\n') + '\n';
}

function writeSection(md) {
  const begin = '<!-- bench:peers begin -->', end = '<!-- bench:peers end -->';
  let doc = readFileSync(DOC, 'utf8');
  const i = doc.indexOf(begin), j = doc.indexOf(end);
  if (i >= 0 && j > i) doc = doc.slice(0, i + begin.length) + '\n' + md + doc.slice(j);
  else doc += `\n## dmc against gltfpack, Draco and naive coding\n\n${begin}\n${md}${end}\n`;
  writeFileSync(DOC, doc);
}

// Draco's connectivity alone, as counted for the Draco curves (frame 0 with
// positions that quantise to zero, 8 bits), in bytes per input
async function dracoConnectivity(seqs) {
  const out = {};
  for (const s of seqs) {
    const a = readPC2(s.anim);
    out[s.name] = (await peers.dracoEncode({ ...a, frames: 1 }, readObjTriangles(s.mesh), 8)).connBytes;
  }
  return out;
}

// measure everything; the results go to WORK/results.json, so that
// `--render` can rewrite the tables and plots without measuring again
async function measure() {
  const t0 = performance.now();
  const seqs = inputs();
  if (!seqs.length) throw new Error('no inputs');
  for (const s of seqs)
    for (const f of [s.anim, s.mesh]) if (!existsSync(f)) throw new Error(`${f} not found (needs ${SHARED})`);
  const points = [], t3 = [];
  for (const s of seqs) {
    const a = readPC2(s.anim);
    s.V = a.vertices;
    s.F = a.frames;
    log(`== ${s.name} (${s.V} x ${s.F})`);
    for (const mode of arg('--modes', 'laplacian,coddyc').split(',').filter(Boolean))
      for (const [kind, targets] of [['bpfv', S.dmc], ['sted', DMC_STED]])
        for (const target of targets) {
          const p = dmcPoint(s, mode, kind, target);
          log(`  dmc ${mode} ${p.setting}: ${p.bytes} bytes, ${p.bpfv.toFixed(3)} bpfv, STED ${p.sted.toFixed(5)}, ` +
              `encode ${p.encode_ms} ms (search ${p.search_s.toFixed(0)} s)`);
          points.push(p);
          if (kind === 'sted' && target === 0.02) t3.push(p);
        }
    if (!args.includes('--no-peers')) points.push(...(await peerPoints(s)));
  }
  if (args.includes('--points-only')) return null;
  if (args.includes('--resume')) await retime(seqs, points);
  const wasmBuild = await dmcDecodeTimes(points.filter((p) => p.file));
  const env = {
    date: new Date().toISOString().slice(0, 16).replace('T', ' ') + ' UTC',
    cpu: `${osCpus()[0].model.replace(/\s+/g, ' ')} x ${osCpus().length}`,
    node: `Node ${process.version}`,
    commit: (() => { try { return run('git', ['rev-parse', '--short', 'HEAD']).trim(); } catch { return '?'; } })(),
    gltfpack: peers.gltfpackVersion(), draco: peers.dracoVersion(),
    meshopt: JSON.parse(readFileSync(`${process.env.BENCH_NODE_MODULES || 'build/bench/node/node_modules'}/meshoptimizer/package.json`, 'utf8')).version,
  };
  const results = { seqs, points, t3, wasmBuild, env, wallS: (performance.now() - t0) / 1e3, resumed: args.includes('--resume') };
  writeFileSync(`${WORK}/results.json`, JSON.stringify(results, null, 1));
  return results;
}

async function main() {
  const results = args.includes('--render') ? JSON.parse(readFileSync(`${WORK}/results.json`, 'utf8')) : await measure();
  if (!results) return;
  writeFileSync(`${BENCH}/peers.csv`, csv(results.points));
  if (writeDocs) writeFileSync(`${PLOTS}/peers.csv`, csv(results.points));
  if (!results.dracoConn) results.dracoConn = await dracoConnectivity(results.seqs);
  const refs = plots(results.seqs, results.points);
  const md = markdown({ ...results, refs });
  writeFileSync(`${BENCH}/peers.md`, md);
  if (writeDocs) writeSection(md);
  process.stdout.write(md);
  log(`bench: ${BENCH}/peers.csv, ${BENCH}/peers.md, plots in ${PLOTS}/${writeDocs ? `, section in ${DOC}` : ''}`);
}

main().catch((e) => {
  console.error(`bench: ${e.message}`);
  process.exit(1);
});
