// Reads little-endian .npy files (uint8 or float32, C order) into typed arrays.
'use strict';
const fs = require('fs');

const DTYPES = {'|u1': ['uint8', Uint8Array], '<f4': ['float32', Float32Array]};

function readNpy(path) {
  const buf = fs.readFileSync(path);
  if (buf.toString('latin1', 0, 6) !== '\x93NUMPY') throw new Error(`${path}: not a .npy file`);
  const major = buf[6];
  const headerLen = major === 1 ? buf.readUInt16LE(8) : buf.readUInt32LE(8);
  const start = major === 1 ? 10 : 12;
  const header = buf.toString('latin1', start, start + headerLen);
  const descr = /'descr':\s*'([^']+)'/.exec(header)[1];
  if (/'fortran_order':\s*True/.test(header)) throw new Error(`${path}: Fortran order`);
  if (!(descr in DTYPES)) throw new Error(`${path}: dtype ${descr} (want |u1 or <f4)`);
  const shape = /'shape':\s*\(([^)]*)\)/.exec(header)[1].split(',')
    .map((s) => s.trim()).filter((s) => s).map(Number);
  const [type, Ctor] = DTYPES[descr];
  const count = shape.reduce((a, b) => a * b, 1);
  const data = new Ctor(count);  // a fresh, aligned copy
  const begin = start + headerLen;
  new Uint8Array(data.buffer).set(buf.subarray(begin, begin + data.byteLength));
  return {type, shape, data};
}

module.exports = {readNpy};
