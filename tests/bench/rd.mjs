// rd.mjs - reading a rate at a given distortion off a measured
// rate-distortion curve (points { bpfv, sted, kg }), for the comparison in
// tests/bench/compare.mjs.

// the lower-left envelope of a curve (drop any point another beats in both
// rate and STED), sorted by rate
export function front(points, key = 'sted') {
  const p = [...points].sort((a, b) => a.bpfv - b.bpfv);
  const f = [];
  for (const q of p) if (!f.length || q[key] < f[f.length - 1][key]) f.push(q);
  return f;
}

// rate at a target distortion: linear interpolation of log(bpfv) against
// log(distortion) between the two envelope points that bracket it; no
// extrapolation, except within 5% of an end of the curve (an optimiser
// asked for STED 0.02 may stop at 0.0203), along the last segment
export function rateAt(points, target, key = 'sted') {
  const f = front(points, key);
  const along = (a, b) => {
    const t = (Math.log(target) - Math.log(a[key])) / (Math.log(b[key]) - Math.log(a[key]));
    return Math.exp(Math.log(a.bpfv) + t * (Math.log(b.bpfv) - Math.log(a.bpfv)));
  };
  if (f.length === 1) return Math.abs(Math.log(f[0][key] / target)) < Math.log(1.05) ? f[0].bpfv : null;
  for (let i = 0; i + 1 < f.length; i++)
    if (f[i][key] >= target && f[i + 1][key] <= target) return along(f[i], f[i + 1]);
  const n = f.length;
  if (f[n - 1][key] > target && f[n - 1][key] < target * 1.05) return along(f[n - 2], f[n - 1]);
  if (f[0][key] < target && f[0][key] > target / 1.05) return along(f[0], f[1]);
  return null;
}

