// The vertex map (vmap chunk) through the wasm decoder: the same map as the
// native decoder (vertex_map_sha256 in the manifest, hashed as
// tests/vectors/vectors.h does), consistent with the welded mesh, gather().
import assert from 'node:assert/strict';
import { test } from 'node:test';
import { createDecoder } from '../../js/dist/index.mjs';
import { manifest, vector, vertexMapHash } from './helpers.mjs';

test('vertex maps: the manifest hash, or null for files without one', async () => {
  const decoder = await createDecoder();
  let seen = 0;
  for (const v of manifest.valid) {
    const a = decoder.decode(vector(v.file));
    if (v.vertex_map_sha256 === null || v.vertex_map_sha256 === undefined) {
      assert.equal(a.vertexMap, null, v.file);
    } else {
      assert.equal(vertexMapHash(a.vertexMap), v.vertex_map_sha256, v.file);
      seen++;
    }
    a.dispose();
  }
  assert.ok(seen >= 2);
});

test('a vertex map fits its mesh: triangles on the same vertices, UVs, gather', async () => {
  const decoder = await createDecoder();
  const a = decoder.decode(vector('vertex_map.dmc'));
  const m = a.vertexMap;
  assert.equal(m.vertexCount, 40);
  assert.equal(a.vertexCount, 35);
  assert.equal(m.originalOrder, false);
  assert.equal(m.uvs.length, 80);
  for (let c = 0; c < a.indices.length; c++) assert.equal(m.source[m.indices[c]], a.indices[c]);
  for (const x of m.uvs) assert.ok(x >= 0 && x <= 1.5 + 1e-6);
  const p = a.positionsAt(3), q = m.gather(p);
  assert.equal(q.length, 120);
  for (let g = 0; g < 40; g++)
    for (let k = 0; k < 3; k++) assert.equal(q[3 * g + k], p[3 * m.source[g] + k]);
  assert.throws(() => m.gather(p, new Float32Array(3)));
  a.dispose();
  const o = decoder.decode(vector('vertex_map_ordered.dmc'));
  assert.equal(o.vertexMap.originalOrder, true);
  assert.equal(o.vertexMap.uvs, null);
  assert.equal(o.vertexMap.vertexCount, 28);
  o.dispose();
});
