#!/usr/bin/env node
// famc.mjs - FAMC mode against Coddyc and Laplacian in docs/BENCHMARKS.md
// ("FAMC"), every figure from dmcenc runs made here:
//   1. the three modes STED-optimised by the same optimiser at STED 0.02
//      and 0.04 on every shared sequence (bpfv, configuration, invocations,
//      clusters), and FAMC's encode and decode times against Coddyc's at
//      the STED 0.02 answers (dmcenc / dmcdec user time, best of 3);
//   2. the paper's tables 1 and 2 in form for FAMC and Coddyc (KG- against
//      STED-optimised configurations at 0.5, 1, 2 and 4 bpfv) on
//      chickenCrossing and pdance;
//   3. the rate-distortion curves of the three modes on the four sequences
//      (the STED-optimised points at those rates and the STED targets), as
//      docs/bench/modes-SEQ.svg.
// Each run's JSON is cached in build/bench/famc/ (--fresh: measure again),
// so an interrupted run resumes; the section goes between
// <!-- bench:famc begin/end --> in docs/BENCHMARKS.md.
//
//   node tests/bench/famc.mjs [--bin build/release/bin] [--data ../shared/data/seq] [--fresh]
//        [--only targets,tables,curves] [--seqs a,b: only these sequences, to fill the cache
//        in parallel runs] [--write: also with --only, into docs/BENCHMARKS.md]
import { execFileSync, spawnSync } from 'node:child_process';
import { existsSync, mkdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { svgPlot } from './svgplot.mjs';

const args = process.argv.slice(2);
const opt = (name, dflt) => (args.indexOf(name) >= 0 ? args[args.indexOf(name) + 1] : dflt);
const bin = opt('--bin', 'build/release/bin');
const data = opt('--data', '../shared/data/seq');
const only = opt('--only', null); // a comma-separated list of the parts
const part = (name) => !only || only.split(',').includes(name);
const CACHE = 'build/bench/famc';
const DOC = 'docs/BENCHMARKS.md';
if (args.includes('--fresh')) rmSync(CACHE, { recursive: true, force: true });
mkdirSync(CACHE, { recursive: true });
mkdirSync('docs/bench', { recursive: true });

const SEQS = ['chickenCrossing', 'pdance', 'pcow', 'horse-gallop'].filter((s) => !opt('--seqs', null) || opt('--seqs').split(',').includes(s));
const MODES = ['laplacian', 'coddyc', 'famc'];
const LABEL = { laplacian: 'Laplacian', coddyc: 'Coddyc', famc: 'FAMC' };
const input = (s) => [join(data, `${s}.pc2`), '--mesh', join(data, `${s}.obj`)];
// one BLAS thread: the bytes repeat (tests/unit/test_targets.c pins these answers)
const env = { ...process.env, OPENBLAS_NUM_THREADS: '1' };
const log = (s) => process.stderr.write(`${s}\n`);

// dmcenc, cached by its arguments; --reorder: the codec's rate without the
// stored vertex order
function cached(key, run) {
  const file = join(CACHE, `${key.replace(/[^A-Za-z0-9.,_-]+/g, '_')}.json`);
  if (existsSync(file)) return JSON.parse(readFileSync(file, 'utf8'));
  const t0 = Date.now();
  const value = run();
  log(`  ${key}: ${((Date.now() - t0) / 1e3).toFixed(0)} s`);
  writeFileSync(file, JSON.stringify(value));
  return value;
}

function optimised(seq, mode, flags) {
  return cached(`${seq}-${mode}-${flags.join('_')}`, () =>
    JSON.parse(execFileSync(join(bin, 'dmcenc'), [...input(seq), '-o', join(CACHE, `${seq}-${mode}.dmc`), '--reorder',
      '--mode', mode, '--no-progress', '-v', '--json', ...flags], { encoding: 'utf8', env, maxBuffer: 1 << 24 })));
}

// the STED- or KG-optimised points at the paper's table rates (--bpfv X
// --metric M), each search starting from the answer at the rate before
// (as --rd-curve chains them: far targets from the defaults need more
// iterations than the search allows)
const RATES = [0.5, 1, 2, 4];
function curve(seq, mode, metric) {
  let start = [];
  return RATES.map((target) => {
    const r = optimised(seq, mode, ['--bpfv', `${target}`, '--metric', metric, ...start]);
    start = config(r).split(' ');
    return { target, bpfv: r.bpfv, basis: r.basis, k: mode === 'famc' ? r.famc_residual : r.k,
      qb: mode === 'famc' ? r.famc_transform : r.qb, inv: r.invocations, met: r.target_met, sted: r.sted, kg: r.kg };
  });
}

// user seconds of a command, best of 3
function userSeconds(cmd, argv) {
  let best = Infinity;
  for (let i = 0; i < 3; i++) {
    const r = spawnSync('/usr/bin/time', ['-f', '%U', cmd, ...argv], { encoding: 'utf8', env });
    if (r.status !== 0) throw new Error(`${cmd} failed: ${r.stderr}`);
    best = Math.min(best, parseFloat(r.stderr.trim().split('\n').pop()));
  }
  return best;
}

// the parameters an answer holds, as dmcenc flags
function config(r) {
  if (r.mode === 'famc')
    return `--famc-first ${r.famc_first} --famc-translation ${r.famc_translation} --famc-transform ${r.famc_transform} ` +
      `--famc-weight ${r.famc_weight} --famc-residual ${r.famc_residual}`;
  return `-b ${r.basis} -k ${r.k.toFixed(3)} --qb ${r.qb.toFixed(3)}`;
}

function timing(seq, mode, r) {
  return cached(`${seq}-${mode}-times`, () => {
    const dmc = join(CACHE, `${seq}-${mode}-t.dmc`), pc2 = join(CACHE, `${seq}-${mode}-t.pc2`);
    const flags = [...input(seq), '-o', dmc, '--reorder', '--mode', mode, '-q', ...config(r).split(' ')];
    const encode = userSeconds(join(bin, 'dmcenc'), flags);
    const decode = userSeconds(join(bin, 'dmcdec'), [dmc, '-o', pc2, '-q']);
    return { encode, decode };
  });
}

function targets(o) {
  o.push('**The three modes STED-optimised** (`dmcenc SEQ.pc2 --mesh SEQ.obj -o x.dmc --reorder --mode M --sted X -v --json`; the same equal-slopes optimiser searches k, QB and B, or FAMC\'s five exponents with the cluster threshold at its default 3; inv. = invocations):', '');
  o.push('| sequence | STED | Laplacian bpfv | Coddyc bpfv | FAMC bpfv | FAMC / Coddyc | FAMC configuration | clusters | FAMC STED, inv. |', '|---|---|---|---|---|---|---|---|---|');
  const times = [];
  for (const s of SEQS)
    for (const t of [0.02, 0.04]) {
      const r = Object.fromEntries(MODES.map((m) => [m, optimised(s, m, ['--sted', `${t}`])]));
      o.push(`| ${s} | ${t} | ${r.laplacian.bpfv.toFixed(3)} | ${r.coddyc.bpfv.toFixed(3)} | ${r.famc.bpfv.toFixed(3)} | ` +
        `${(r.famc.bpfv / r.coddyc.bpfv).toFixed(2)}x | \`${config(r.famc)}\` | ${r.famc.clusters} | ` +
        `${r.famc.sted.toFixed(5)}, ${r.famc.invocations} |`);
      if (t === 0.02) times.push({ s, c: timing(s, 'coddyc', r.coddyc), f: timing(s, 'famc', r.famc), r });
    }
  o.push('');
  o.push('**FAMC\'s encode and decode against Coddyc\'s** at the STED 0.02 answers above (user seconds of `dmcenc` at the configuration found and of `dmcdec x.dmc -o x.pc2`, files included, best of 3):', '');
  o.push('| sequence | Coddyc encode / decode s | FAMC encode / decode s | FAMC / Coddyc encode | decode | bytes FAMC / Coddyc |', '|---|---|---|---|---|---|');
  for (const { s, c, f, r } of times)
    o.push(`| ${s} | ${c.encode.toFixed(2)} / ${c.decode.toFixed(2)} | ${f.encode.toFixed(2)} / ${f.decode.toFixed(2)} | ` +
      `${(f.encode / c.encode).toFixed(1)}x | ${(f.decode / c.decode).toFixed(1)}x | ${(r.famc.bytes / r.coddyc.bytes).toFixed(2)}x |`);
  o.push('');
}

function tables(o) {
  for (const s of ['chickenCrossing', 'pdance'].filter((s) => SEQS.includes(s)))
    for (const mode of ['famc', 'coddyc'])
      for (const metric of ['kg', 'sted']) {
        const rows = curve(s, mode, metric);
        o.push(`**${s}, ${LABEL[mode]}, optimised for ${metric.toUpperCase()}** (\`--bpfv X --metric ${metric} --mode ${mode}\`, X = ${RATES.join(', ')})`, '');
        o.push(mode === 'famc' ? '| residual | transform | bpfv | STED | KG | invocations |' : '| k (QR) | QB | B (BV) | bpfv | STED | KG | invocations |');
        o.push(mode === 'famc' ? '|---|---|---|---|---|---|' : '|---|---|---|---|---|---|---|');
        let total = 0;
        for (const r of rows) {
          total += r.inv;
          const cfg = mode === 'famc' ? `${r.k} | ${r.qb}` : `${r.k.toFixed(3)} | ${r.qb.toFixed(2)} | ${r.basis}`;
          o.push(`| ${cfg} | ${r.bpfv.toFixed(2)} | ${r.sted.toExponential(2)} | ${r.kg.toFixed(3)} | ${r.inv}${r.met ? '' : ' (not met)'} |`);
        }
        o.push('', `${total} invocations for ${rows.length} points.`, '');
      }
}

function curves(o) {
  o.push(`**Rate-distortion curves of the three modes** (STED-optimised: \`--bpfv X --metric sted --mode M\`, X = ${RATES.join(', ')}, and the STED 0.02 and 0.04 answers):`, '');
  const refs = [];
  o.push(`| sequence | mode | ${RATES.map((r) => `STED at ${r} bpfv`).join(' | ')} |`, `|---|---|${RATES.map(() => '---|').join('')}`);
  for (const s of SEQS)
    for (const m of MODES)
      o.push(`| ${s} | ${LABEL[m]} | ${curve(s, m, 'sted').map((p) => `${p.sted.toExponential(2)}${Math.abs(p.bpfv / p.target - 1) > 0.01 ? ` (at ${p.bpfv.toFixed(2)})` : ''}`).join(' | ')} |`);
  o.push('');
  for (const s of SEQS) {
    const series = MODES.map((m) => ({
      name: `dmc ${LABEL[m]}`,
      points: [...curve(s, m, 'sted'), ...[0.02, 0.04].map((t) => optimised(s, m, ['--sted', `${t}`]))]
        .map((p) => [p.bpfv, p.sted]).sort((a, b) => a[0] - b[0]),
    }));
    const file = `docs/bench/modes-${s}.svg`;
    writeFileSync(file, svgPlot({ title: `${s}: the three modes, rate against STED`, xLabel: 'bits per frame and vertex (bpfv, log)', yLabel: 'STED (log)', series }));
    refs.push(`![${s}: the three modes](${file.replace(/^docs\//, '')})`);
  }
  o.push(refs.join(' '), '');
}

function writeSection(md) {
  const begin = '<!-- bench:famc begin -->', end = '<!-- bench:famc end -->';
  let doc = readFileSync(DOC, 'utf8');
  const i = doc.indexOf(begin), j = doc.indexOf(end);
  if (i >= 0 && j > i) doc = doc.slice(0, i + begin.length) + '\n' + md + doc.slice(j);
  else doc += `\n## FAMC\n\n${begin}\n${md}${end}\n`;
  writeFileSync(DOC, doc);
}

if (!existsSync(join(data, 'pdance.pc2'))) {
  console.error(`famc.mjs: ${data} has no shared sequences`);
  process.exit(1);
}
const o = [`_Generated by \`node tests/bench/famc.mjs\` (make bench) at dmc ${execFileSync('git', ['rev-parse', '--short', 'HEAD'], { encoding: 'utf8' }).trim()}, one BLAS thread._`, ''];
if (part('targets')) targets(o);
if (part('tables')) tables(o);
if (part('curves')) curves(o);
else o.push('The rate-distortion curves of the three modes: not measured in this run (`--only curves`).', '');
const md = o.join('\n') + '\n';
if (!only || args.includes('--write')) writeSection(md);
process.stdout.write(md);
