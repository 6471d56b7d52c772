// svgplot.mjs - a log-log line chart as a standalone SVG string, for the
// rate-distortion plots of `make bench` (no dependency, so the bench runs on
// a fresh machine without a plotting stack).
//
//   svgPlot({ title, xLabel, yLabel, series: [{ name, points: [[x, y], ...] }] }) -> string

const COLORS = ['#d62728', '#ff7f0e', '#1f77b4', '#2ca02c', '#7f7f7f', '#9467bd', '#8c564b'];
const MARKS = ['circle', 'square', 'diamond', 'triangle', 'cross', 'circle', 'square'];
const esc = (s) => String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;');

function logTicks(lo, hi) {
  const ticks = [];
  for (let e = Math.floor(Math.log10(lo)); e <= Math.ceil(Math.log10(hi)); e++)
    for (const m of [1, 2, 5]) {
      const v = m * 10 ** e;
      if (v >= lo * 0.999 && v <= hi * 1.001) ticks.push(v);
    }
  return ticks;
}

function fmt(v) {
  return v >= 1 ? String(Math.round(v * 100) / 100) : String(Number(v.toPrecision(2)));
}

function marker(kind, x, y, c) {
  const r = 3.5;
  switch (kind) {
    case 'square': return `<rect x="${x - r}" y="${y - r}" width="${2 * r}" height="${2 * r}" fill="${c}"/>`;
    case 'diamond': return `<path d="M${x} ${y - r - 1}L${x + r + 1} ${y}L${x} ${y + r + 1}L${x - r - 1} ${y}Z" fill="${c}"/>`;
    case 'triangle': return `<path d="M${x} ${y - r - 1}L${x + r + 1} ${y + r}L${x - r - 1} ${y + r}Z" fill="${c}"/>`;
    case 'cross': return `<path d="M${x - r} ${y - r}L${x + r} ${y + r}M${x - r} ${y + r}L${x + r} ${y - r}" stroke="${c}" stroke-width="2"/>`;
    default: return `<circle cx="${x}" cy="${y}" r="${r}" fill="${c}"/>`;
  }
}

export function svgPlot({ title, xLabel, yLabel, series, width = 640, height = 420 }) {
  const pts = series.flatMap((s) => s.points).filter(([x, y]) => x > 0 && y > 0);
  if (!pts.length) return `<svg xmlns="http://www.w3.org/2000/svg" width="${width}" height="80"><text x="10" y="40">${esc(title)}: no data</text></svg>\n`;
  const xs = pts.map((p) => p[0]), ys = pts.map((p) => p[1]);
  const pad = (lo, hi) => [10 ** (Math.log10(lo) - 0.05), 10 ** (Math.log10(hi) + 0.05)];
  const [x0, x1] = pad(Math.min(...xs), Math.max(...xs)), [y0, y1] = pad(Math.min(...ys), Math.max(...ys));
  const L = 64, R = 170, T = 34, B = 50, W = width - L - R, H = height - T - B;
  const px = (x) => L + ((Math.log10(x) - Math.log10(x0)) / (Math.log10(x1) - Math.log10(x0))) * W;
  const py = (y) => T + H - ((Math.log10(y) - Math.log10(y0)) / (Math.log10(y1) - Math.log10(y0))) * H;
  const o = [];
  o.push(`<svg xmlns="http://www.w3.org/2000/svg" width="${width}" height="${height}" viewBox="0 0 ${width} ${height}" font-family="sans-serif" font-size="12">`);
  o.push(`<rect width="${width}" height="${height}" fill="white"/>`);
  o.push(`<text x="${L + W / 2}" y="20" text-anchor="middle" font-size="14" font-weight="bold">${esc(title)}</text>`);
  for (const t of logTicks(x0, x1))
    o.push(`<line x1="${px(t)}" y1="${T}" x2="${px(t)}" y2="${T + H}" stroke="#e5e5e5"/><text x="${px(t)}" y="${T + H + 16}" text-anchor="middle">${fmt(t)}</text>`);
  for (const t of logTicks(y0, y1))
    o.push(`<line x1="${L}" y1="${py(t)}" x2="${L + W}" y2="${py(t)}" stroke="#e5e5e5"/><text x="${L - 6}" y="${py(t) + 4}" text-anchor="end">${fmt(t)}</text>`);
  o.push(`<rect x="${L}" y="${T}" width="${W}" height="${H}" fill="none" stroke="#333"/>`);
  o.push(`<text x="${L + W / 2}" y="${height - 12}" text-anchor="middle">${esc(xLabel)}</text>`);
  o.push(`<text transform="translate(16 ${T + H / 2}) rotate(-90)" text-anchor="middle">${esc(yLabel)}</text>`);
  series.forEach((s, i) => {
    const c = s.color || COLORS[i % COLORS.length], m = MARKS[i % MARKS.length];
    const p = s.points.filter(([x, y]) => x > 0 && y > 0).sort((a, b) => a[0] - b[0]);
    if (p.length > 1) o.push(`<polyline fill="none" stroke="${c}" stroke-width="1.5" points="${p.map(([x, y]) => `${px(x).toFixed(1)},${py(y).toFixed(1)}`).join(' ')}"/>`);
    for (const [x, y] of p) o.push(marker(m, px(x), py(y), c));
    const ly = T + 10 + i * 20;
    o.push(marker(m, L + W + 18, ly, c), `<text x="${L + W + 30}" y="${ly + 4}">${esc(s.name)}</text>`);
  });
  o.push('</svg>');
  return o.join('\n') + '\n';
}
