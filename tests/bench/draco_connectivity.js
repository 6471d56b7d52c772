// tests/bench/draco_connectivity.js - Draco's Edgebreaker on the shared
// meshes: each .obj encoded with Edgebreaker at speed 0 (its best
// compression), positions quantised to 1 bit (almost all of the file is then
// connectivity) and to 11 bits, to compare with bench_connectivity. Run by
// `make draco-bench` (draco3d from npm in build/draco, used for nothing
// else): node draco_connectivity.js SEQ_DIR
const fs = require('fs');
const draco3d = require('draco3d');
const dir = process.argv[2];
draco3d.createEncoderModule({}).then((m) => {
  for (const name of ['chickenCrossing', 'pcow', 'pdance', 'horse-gallop']) {
    const text = fs.readFileSync(`${dir}/${name}.obj`, 'utf8');
    const pos = [], faces = [];
    for (const line of text.split('\n')) {
      const t = line.trim().split(/\s+/);
      if (t[0] === 'v') pos.push(+t[1], +t[2], +t[3]);
      else if (t[0] === 'f') {
        const idx = t.slice(1).map((s) => parseInt(s.split('/')[0], 10) - 1);
        for (let i = 1; i + 1 < idx.length; i++) faces.push(idx[0], idx[i], idx[i + 1]);
      }
    }
    const V = pos.length / 3;
    for (const bits of [1, 11]) {
      const enc = new m.Encoder(), builder = new m.MeshBuilder(), mesh = new m.Mesh();
      builder.AddFacesToMesh(mesh, faces.length / 3, new Uint32Array(faces));
      builder.AddFloatAttributeToMesh(mesh, m.POSITION, V, 3, new Float32Array(pos));
      enc.SetEncodingMethod(m.MESH_EDGEBREAKER_ENCODING);
      enc.SetSpeedOptions(0, 0);
      enc.SetAttributeQuantization(m.POSITION, bits);
      const arr = new m.DracoInt8Array();
      const size = enc.EncodeMeshToDracoBuffer(mesh, arr);
      console.log(`${name} V=${V} T=${faces.length / 3} quant=${bits} bytes=${size} bits/V=${(size * 8 / V).toFixed(2)}`);
      m.destroy(arr); m.destroy(mesh); m.destroy(builder); m.destroy(enc);
    }
  }
});
