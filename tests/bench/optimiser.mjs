#!/usr/bin/env node
// optimiser.mjs - the equal-slopes optimiser's figures in docs/BENCHMARKS.md
// ("Encoding to a target"): Laplacian against Coddyc, both STED-optimised, at
// STED 0.01, 0.02 and 0.04 on every shared sequence; the paper's tables 1
// and 2 in form (KG- against STED-optimised configurations at fixed rates)
// for chickenCrossing and pdance; the optimiser against the exhaustive grid;
// the Laplacian coding tools one by one at STED 0.02 (ablation).
// Prints Markdown; every figure comes from dmcenc runs made here.
//
//   node tests/bench/optimiser.mjs [--bin build/release/bin] [--data ../shared/data/seq]
//        [--only compare|tables|grid|ablation] [--quick]
//
// --quick: pdance only, STED 0.02 only, rates 0.5 and 1 only.
import { execFileSync } from 'node:child_process';
import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';

const args = process.argv.slice(2);
const opt = (name, dflt) => {
    const i = args.indexOf(name);
    return i >= 0 ? args[i + 1] : dflt;
};
const bin = opt('--bin', 'build/release/bin');
const data = opt('--data', '../shared/data/seq');
const only = opt('--only', null);
const quick = args.includes('--quick');
const work = mkdtempSync(join(tmpdir(), 'dmc-opt-'));

const sequences = quick ? ['pdance'] : ['chickenCrossing', 'pdance', 'pcow', 'horse-gallop'];
const input = (s) => [join(data, `${s}.pc2`), '--mesh', join(data, `${s}.obj`)];

// one BLAS thread: the bytes repeat, and tests/unit/test_targets.c pins these answers
const env = { ...process.env, OPENBLAS_NUM_THREADS: '1' };

// --reorder: the codec's rate, without the stored vertex order the CLI keeps by default
function dmcenc(extra) {
    const out = execFileSync(join(bin, 'dmcenc'), [...extra, '--reorder'], { encoding: 'utf8', maxBuffer: 1 << 24, env });
    return out;
}

// One optimised encode, measured: the JSON report of dmcenc -v --json.
function optimised(seq, flags) {
    const t0 = process.hrtime.bigint();
    const json = JSON.parse(dmcenc([...input(seq), '-o', join(work, 'x.dmc'), '--no-progress', '-v', '--json', ...flags]));
    json.wall_s = Number(process.hrtime.bigint() - t0) / 1e9;
    return json;
}

const f3 = (x) => x.toFixed(3);
const e3 = (x) => x.toPrecision(3);
const pct = (x) => `${(100 * x).toFixed(1)}%`;

function compare() {
    const targets = quick ? [0.02] : [0.01, 0.02, 0.04];
    console.log('| sequence | STED | Laplacian bpfv | configuration | Coddyc bpfv | configuration | Laplacian saves |');
    console.log('|---|---|---|---|---|---|---|');
    const savings = {};
    for (const s of sequences) {
        for (const t of targets) {
            const l = optimised(s, ['--sted', `${t}`, '--mode', 'laplacian']);
            const c = optimised(s, ['--sted', `${t}`, '--mode', 'coddyc']);
            const saving = 1 - l.bpfv / c.bpfv;
            (savings[t] ??= []).push(saving);
            const cfg = (r) => `\`-b ${r.basis} -k ${r.k.toFixed(2)} --qb ${r.qb.toFixed(2)}\` (STED ${e3(r.sted)}, ${r.invocations} inv., ${(r.optimise_ms / 1e3).toFixed(1)} s)`;
            console.log(`| ${s} | ${t} | ${f3(l.bpfv)} | ${cfg(l)} | ${f3(c.bpfv)} | ${cfg(c)} | ${pct(saving)} |`);
        }
    }
    console.log();
    for (const t of targets) {
        const v = savings[t];
        console.log(`Average saving at STED ${t}: ${pct(v.reduce((a, b) => a + b, 0) / v.length)} over ${v.length} sequences.`);
    }
    console.log();
}

function tables() {
    // one chained curve (each point starts from the one before): far
    // targets from the defaults need more iterations than the search allows
    const rates = quick ? ['0.5:1:0.5'] : ['0.5:4:0.5'];
    for (const s of quick ? ['pdance'] : ['chickenCrossing', 'pdance']) {
        const rows = {};
        for (const metric of ['kg', 'sted']) {
            for (const r of rates) {
                const csv = join(work, `${s}-${metric}.csv`);
                dmcenc([...input(s), '--rd-curve', r, '--metric', metric, '--modes', 'laplacian', '--csv', csv, '--no-progress']);
                const lines = execFileSync('cat', [csv], { encoding: 'utf8' }).trim().split('\n').slice(1);
                for (const line of lines) {
                    const [, , target, bpfv, , basis, k, qb, inv, met, sted, kg] = line.split(',');
                    (rows[metric] ??= []).push({ target, bpfv: +bpfv, basis, k: +k, qb: +qb, inv: +inv, met, sted: +sted, kg: +kg });
                }
            }
        }
        for (const metric of ['kg', 'sted']) {
            console.log(`**${s}, optimised for ${metric.toUpperCase()}** (Laplacian mode)`);
            console.log();
            console.log('| k (QR) | QB | B (BV) | bpfv | STED | KG | invocations |');
            console.log('|---|---|---|---|---|---|---|');
            let total = 0;
            for (const r of rows[metric]) {
                total += r.inv;
                console.log(`| ${r.k.toFixed(3)} | ${r.qb.toFixed(2)} | ${r.basis} | ${r.bpfv.toFixed(2)} | ${r.sted.toExponential(2)} | ${r.kg.toFixed(3)} | ${r.inv}${r.met === '1' ? '' : ' (not met)'} |`);
            }
            console.log();
            console.log(`${total} invocations for ${rows[metric].length} points.`);
            console.log();
        }
    }
}

function grid() {
    const s = 'pdance';
    const eq = optimised(s, ['--sted', '0.02']);
    const ex = optimised(s, ['--sted', '0.02', '--exhaustive']);
    console.log('| search | found | bpfv | STED | invocations | time |');
    console.log('|---|---|---|---|---|---|');
    for (const [name, r] of [['equal slopes', eq], ['grid (--exhaustive)', ex]])
        console.log(`| ${name} | \`-b ${r.basis} -k ${r.k.toFixed(2)} --qb ${r.qb.toFixed(2)}\` | ${f3(r.bpfv)} | ${e3(r.sted)} | ${r.invocations} | ${(r.optimise_ms / 1e3).toFixed(1)} s |`);
    console.log();
}

// One encode at fixed parameters: rate and STED from dmcenc -v --json.
function fixed(seq, flags) {
    return JSON.parse(dmcenc([...input(seq), '-o', join(work, 'x.dmc'), '-v', '--json', ...flags]));
}

// Each coding tool's effect at STED 0.02, without the optimiser's landing
// noise: B and QB held at the configuration the full codec's search finds
// (Coddyc: its own), k swept in steps of 0.2 and the rate interpolated in
// log-rate against log-STED at exactly 0.02.
function rateAtSted(seq, flags, B, QB, target) {
    const points = [];
    for (let k = 1.6; k <= 5.01; k += 0.2) {
        const r = fixed(seq, ['-b', `${B}`, '--qb', `${QB}`, '-k', k.toFixed(2), ...flags]);
        points.push(r);
        if (r.sted < target * 0.9)
            break;
    }
    points.sort((a, b) => a.sted - b.sted);
    for (let i = 0; i + 1 < points.length; i++) {
        const a = points[i], b = points[i + 1];
        if (a.sted <= target && target <= b.sted) {
            const t = (Math.log(target) - Math.log(a.sted)) / (Math.log(b.sted) - Math.log(a.sted));
            return Math.exp(Math.log(a.bpfv) + t * (Math.log(b.bpfv) - Math.log(a.bpfv)));
        }
    }
    return NaN;
}

function ablation() {
    const variants = [
        ['Tutte weights, no noise shaping', ['--geometry-columns', '0', '--noise-shaping', '0']],
        ['+ noise shaping 0.5', ['--geometry-columns', '0']],
        ['+ geometric weights, C = 3', ['--geometry-columns', '3']],
        ['+ C = 3 or 4 per segment (the defaults)', []],
    ];
    const seqs = quick ? ['pdance'] : sequences;
    console.log(`| change | ${seqs.join(' | ')} |`);
    console.log(`|---|${seqs.map(() => '---|').join('')}`);
    const rows = variants.map(() => []), coddyc = [];
    for (const s of seqs) {
        const l = optimised(s, ['--sted', '0.02']);
        const c = optimised(s, ['--sted', '0.02', '--mode', 'coddyc']);
        variants.forEach(([, flags], i) => rows[i].push(rateAtSted(s, flags, l.basis, l.qb, 0.02)));
        coddyc.push(rateAtSted(s, ['--mode', 'coddyc'], c.basis, c.qb, 0.02));
    }
    variants.forEach(([name], i) => console.log(`| Laplacian: ${name} | ${rows[i].map((r, j) => `${f3(r)} (${pct(1 - r / coddyc[j])})`).join(' | ')} |`));
    console.log(`| Coddyc | ${coddyc.map(f3).join(' | ')} |`);
    console.log();
    console.log('bpfv at STED 0.02 (in brackets: the saving against Coddyc).');
    console.log();
}

try {
    if (!existsSync(join(data, 'pdance.pc2'))) {
        console.error(`optimiser.mjs: ${data} has no shared sequences`);
        process.exit(1);
    }
    if (!only || only === 'compare') compare();
    if (!only || only === 'tables') tables();
    if (!only || only === 'grid') grid();
    if (!only || only === 'ablation') ablation();
} finally {
    rmSync(work, { recursive: true, force: true });
}
