#!/usr/bin/env node
// make_bunny.js — writes the bundled bunny files from the npm package `bunny` (Mikola Lysenko's
// copy of the Stanford bunny, the low-resolution reconstruction of the Stanford 3D Scanning
// Repository: 1839 vertices, 3674 triangles, about 10 units tall with y up):
//   scenes/pbrt/bunny.ply  binary little-endian PLY (positions, smooth vertex normals, triangles)
//   scenes/gltf/bunny.glb  a glTF 2.0 scene: the bunny under a node transform (scale 0.1, turned
//                          30 degrees), a checkered ground (a base-colour texture), an emissive
//                          panel, a KHR_lights_punctual spot light and a camera
// Run from the repository root after `npm install bunny@1.0.1` somewhere on NODE_PATH:
//   NODE_PATH=/path/to/node_modules node scenes/tools/make_bunny.js
// The output is deterministic; the build never runs this (the files are committed).
'use strict';
const fs = require('fs');
const path = require('path');
const zlib = require('zlib');
const bunny = require('bunny');

const root = path.join(__dirname, '..');
const P = bunny.positions, F = bunny.cells;

// smooth normals: area-weighted face normals summed per vertex
function normals(pos, cells) {
  const n = pos.map(() => [0, 0, 0]);
  for (const [a, b, c] of cells) {
    const e1 = [0, 1, 2].map(k => pos[b][k] - pos[a][k]), e2 = [0, 1, 2].map(k => pos[c][k] - pos[a][k]);
    const f = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]];
    for (const v of [a, b, c]) for (let k = 0; k < 3; k++) n[v][k] += f[k];
  }
  return n.map(v => { const l = Math.hypot(v[0], v[1], v[2]) || 1; return v.map(x => x / l); });
}
const N = normals(P, F);

// ---- PLY ----
function writePly(file) {
  const head = 'ply\nformat binary_little_endian 1.0\ncomment the Stanford bunny (npm package bunny 1.0.1), by make_bunny.js\n' +
    `element vertex ${P.length}\nproperty float x\nproperty float y\nproperty float z\n` +
    'property float nx\nproperty float ny\nproperty float nz\n' +
    `element face ${F.length}\nproperty list uchar int vertex_indices\nend_header\n`;
  const body = Buffer.alloc(P.length * 24 + F.length * 13);
  let o = 0;
  P.forEach((p, i) => { for (const x of [...p, ...N[i]]) { body.writeFloatLE(x, o); o += 4; } });
  for (const f of F) { body.writeUInt8(3, o++); for (const i of f) { body.writeInt32LE(i, o); o += 4; } }
  fs.writeFileSync(file, Buffer.concat([Buffer.from(head, 'ascii'), body]));
}

// ---- PNG (8-bit RGB, no filtering) ----
function crc32(buf) {
  let c, crc = 0xffffffff;
  for (let n = 0; n < buf.length; n++) {
    c = (crc ^ buf[n]) & 0xff;
    for (let k = 0; k < 8; k++) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    crc = (crc >>> 8) ^ c;
  }
  return (crc ^ 0xffffffff) >>> 0;
}
function png(w, h, pixel) {
  const raw = Buffer.alloc(h * (1 + 3 * w));
  for (let y = 0; y < h; y++) {
    raw[y * (1 + 3 * w)] = 0;
    for (let x = 0; x < w; x++) pixel(x, y).forEach((v, k) => { raw[y * (1 + 3 * w) + 1 + 3 * x + k] = v; });
  }
  const chunk = (type, data) => {
    const len = Buffer.alloc(4); len.writeUInt32BE(data.length);
    const td = Buffer.concat([Buffer.from(type, 'ascii'), data]);
    const crc = Buffer.alloc(4); crc.writeUInt32BE(crc32(td));
    return Buffer.concat([len, td, crc]);
  };
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(w, 0); ihdr.writeUInt32BE(h, 4); ihdr[8] = 8; ihdr[9] = 2;
  return Buffer.concat([Buffer.from([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]), chunk('IHDR', ihdr),
    chunk('IDAT', zlib.deflateSync(raw, { level: 9 })), chunk('IEND', Buffer.alloc(0))]);
}

// ---- glTF (binary) ----
function writeGlb(file) {
  const chunks = [], views = [], accessors = [];
  let offset = 0;
  function view(buf, target) {
    const pad = (4 - (buf.length % 4)) % 4;
    views.push(Object.assign({ buffer: 0, byteOffset: offset, byteLength: buf.length }, target ? { target } : {}));
    chunks.push(buf, Buffer.alloc(pad));
    offset += buf.length + pad;
    return views.length - 1;
  }
  function floats(arr, type, minmax) {
    const flat = arr.flat(), b = Buffer.alloc(flat.length * 4);
    flat.forEach((x, i) => b.writeFloatLE(x, 4 * i));
    const a = { bufferView: view(b, 34962), componentType: 5126, count: arr.length, type };
    if (minmax) {
      a.min = [0, 1, 2].map(k => Math.min(...arr.map(p => Math.fround(p[k]))));
      a.max = [0, 1, 2].map(k => Math.max(...arr.map(p => Math.fround(p[k]))));
    }
    accessors.push(a);
    return accessors.length - 1;
  }
  function indices(cells) {
    const flat = cells.flat(), b = Buffer.alloc(flat.length * 4);
    flat.forEach((x, i) => b.writeUInt32LE(x, 4 * i));
    accessors.push({ bufferView: view(b, 34963), componentType: 5125, count: flat.length, type: 'SCALAR' });
    return accessors.length - 1;
  }
  // bunny
  const bunnyMesh = { primitives: [{ attributes: { POSITION: floats(P, 'VEC3', true), NORMAL: floats(N, 'VEC3') },
    indices: indices(F), material: 0 }] };
  // ground: 4 x 4 at y = 0, uv 0..4 (the texture repeats)
  const gp = [[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]], gn = gp.map(() => [0, 1, 0]);
  const guv = [[0, 4], [4, 4], [4, 0], [0, 0]];
  const ground = { primitives: [{ attributes: { POSITION: floats(gp, 'VEC3', true), NORMAL: floats(gn, 'VEC3'),
    TEXCOORD_0: floats(guv, 'VEC2') }, indices: indices([[0, 3, 2], [0, 2, 1]]), material: 1 }] };
  // emissive panel facing +z
  const pp = [[-0.6, 0.3, 0], [0.6, 0.3, 0], [0.6, 1.1, 0], [-0.6, 1.1, 0]];
  const panel = { primitives: [{ attributes: { POSITION: floats(pp, 'VEC3', true) }, indices: indices([[0, 1, 2], [0, 2, 3]]),
    material: 2 }] };
  // 16 x 16 texture: 2 x 2 squares of 8 px, light and dark
  const img = png(16, 16, (x, y) => ((x >> 3) + (y >> 3)) % 2 ? [60, 70, 90] : [210, 205, 190]);
  const imgView = view(img);
  const bin = Buffer.concat(chunks);
  const s = Math.sin(Math.PI / 12), c = Math.cos(Math.PI / 12); // 30 degrees about y
  const tilt = -Math.atan2(0.45, 3.2) / 2;                        // the camera looks down at the bunny
  const doc = {
    asset: { version: '2.0', generator: 'photond scenes/tools/make_bunny.js' },
    extensionsUsed: ['KHR_lights_punctual', 'KHR_materials_emissive_strength'],
    extensions: { KHR_lights_punctual: { lights: [
      { name: 'key', type: 'spot', color: [1, 0.95, 0.85], intensity: 40, spot: { innerConeAngle: 0.35, outerConeAngle: 0.6 } }] } },
    scene: 0,
    scenes: [{ nodes: [0, 1, 2, 3, 4] }],
    nodes: [
      { name: 'bunny', mesh: 0, translation: [0.05, -0.03, 0], rotation: [0, s, 0, c], scale: [0.1, 0.1, 0.1] },
      { name: 'ground', mesh: 1 },
      { name: 'panel', mesh: 2, translation: [0, 0, -1.2] },
      { name: 'camera', camera: 0, translation: [0, 0.9, 3.2], rotation: [Math.sin(tilt), 0, 0, Math.cos(tilt)] },
      { name: 'key light', translation: [0.8, 2.6, 1.2], rotation: [-Math.SQRT1_2, 0, 0, Math.SQRT1_2],
        extensions: { KHR_lights_punctual: { light: 0 } } },
    ],
    cameras: [{ type: 'perspective', perspective: { yfov: 0.6, aspectRatio: 1.0, znear: 0.05 } }],
    meshes: [bunnyMesh, ground, panel],
    materials: [
      { name: 'terracotta', pbrMetallicRoughness: { baseColorFactor: [0.8, 0.45, 0.3, 1], metallicFactor: 0, roughnessFactor: 0.45 } },
      { name: 'tiles', pbrMetallicRoughness: { baseColorTexture: { index: 0 }, metallicFactor: 0, roughnessFactor: 0.8 } },
      { name: 'panel', emissiveFactor: [1, 0.9, 0.75], extensions: { KHR_materials_emissive_strength: { emissiveStrength: 4 } },
        pbrMetallicRoughness: { baseColorFactor: [0.1, 0.1, 0.1, 1], metallicFactor: 0, roughnessFactor: 1 } },
    ],
    textures: [{ source: 0 }],
    images: [{ bufferView: imgView, mimeType: 'image/png' }],
    buffers: [{ byteLength: bin.length }],
    bufferViews: views,
    accessors,
  };
  let json = Buffer.from(JSON.stringify(doc), 'utf8');
  json = Buffer.concat([json, Buffer.alloc((4 - (json.length % 4)) % 4, 0x20)]);
  const header = Buffer.alloc(12), jh = Buffer.alloc(8), bh = Buffer.alloc(8);
  header.write('glTF', 0, 'ascii'); header.writeUInt32LE(2, 4); header.writeUInt32LE(12 + 8 + json.length + 8 + bin.length, 8);
  jh.writeUInt32LE(json.length, 0); jh.write('JSON', 4, 'ascii');
  bh.writeUInt32LE(bin.length, 0); bh.write('BIN\0', 4, 'ascii');
  fs.writeFileSync(file, Buffer.concat([header, jh, json, bh, bin]));
}

fs.mkdirSync(path.join(root, 'pbrt'), { recursive: true });
fs.mkdirSync(path.join(root, 'gltf'), { recursive: true });
writePly(path.join(root, 'pbrt', 'bunny.ply'));
writeGlb(path.join(root, 'gltf', 'bunny.glb'));
console.log(`bunny: ${P.length} vertices, ${F.length} triangles`);
