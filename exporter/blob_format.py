"""The hydra-rt blob: one flat, little-endian, mmap-able file.

    header (128 B) | config JSON | [metadata JSON] | tensor table (128 B per entry) | data

Every tensor's data starts on a 64-byte boundary. The header's CRC-32 (zlib
polynomial) covers every byte after the header. Version 2 added an optional
metadata JSON section (version 2: the accuracy table of exporter/gate.py;
version 3: provenance and that table, exporter/provenance.py). Version 3
stores every weight in its canonical layout (convs [Cout, Cin, kh, kw],
linears [out, in], the LSTM as PyTorch's weight_ih / weight_hh / bias_ih /
bias_hh); the runtime packs them at load for the CPU at hand. Versions 1 and 2
stored the runtime's old kernel layouts (exporter/legacy_layout.py reads them
back to canonical). The C++ reader with all its validation is
runtime/blob/blob_reader.cc; keep the two in step.

Header (offsets in bytes)                 Tensor entry
  0  magic "HYDRARTB"                        0  name, NUL-padded (<= 63 bytes)
  8  u32 format version (1 to 3)             64  u32 dtype (1 f32, 2 f16, 3 i8, 4 u8, 5 bf16,
                                                       6 i16)
 12  u32 header size (128)                  68  u32 rank (0..4)
 16  u64 file size                          72  u32 dims[4] (unused = 0)
 24  u32 endian tag 0x01020304              88  u64 data offset (from data start)
 28  u32 flags (v3: 1, canonical layouts)  96  u64 data bytes
 32  u64 config offset, 40 u64 size        104  u64 scale offset (i8, i16: f32 per channel)
 48  u64 table offset, 56 u32 count        112  u32 scale count
 60  u32 table entry size (128)            116  u32 quantization axis
 64  u64 data offset, 72 u64 data size     120  u64 reserved (0)
 80  u32 alignment (64)
 84  u32 checksum kind (1 = CRC-32)
 88  u32 checksum
 92  v2+: u64 metadata offset, 100 u64 size (0, 0: none); v1: zero
108  reserved, zero, to 128
"""
import json
import struct
import zlib

import numpy as np

MAGIC = b"HYDRARTB"
VERSION = 3
VERSIONS = (1, 2, 3)  # 1: no metadata section; 1, 2: kernel layouts (legacy_layout.py)
HEADER_SIZE = 128
ENTRY_SIZE = 128
ALIGN = 64
ENDIAN_TAG = 0x01020304
FLAG_CANONICAL = 1  # set exactly in version 3: a flipped version bit cannot pass as another
CHECKSUM_CRC32 = 1
NAME_BYTES = 64

# bfloat16 (a float32's top 16 bits; numpy has no such type): arrays of this
# one-field dtype hold the bit patterns (to_bf16, bf16_to_f32).
BF16 = np.dtype([("bf16", "<u2")])
DTYPES = {np.dtype(np.float32): 1, np.dtype(np.float16): 2, np.dtype(np.int8): 3,
          np.dtype(np.uint8): 4, BF16: 5, np.dtype(np.int16): 6}
DTYPE_NAMES = {1: "f32", 2: "f16", 3: "i8", 4: "u8", 5: "bf16", 6: "i16"}

_HEADER = struct.Struct("<8sIIQIIQQQIIQQIIIQQ20x")
_ENTRY = struct.Struct("<64sII4IQQQIIQ")
assert _HEADER.size == HEADER_SIZE and _ENTRY.size == ENTRY_SIZE


def to_bf16(array):
    """float32 array -> BF16 array, each value rounded to nearest, ties to even
    (as the runtime's FloatToBf16; NaN stays NaN)."""
    bits = np.ascontiguousarray(array, dtype=np.float32).view(np.uint32)
    rounded = ((bits + 0x7FFF + ((bits >> 16) & 1)) >> 16).astype(np.uint16)
    nan = (bits & 0x7FFFFFFF) > 0x7F800000
    rounded[nan] = (bits[nan] >> 16).astype(np.uint16) | 0x40
    return rounded.view(BF16)


def bf16_to_f32(array):
    """BF16 array -> the float32 values it holds (exactly)."""
    return (np.ascontiguousarray(array).view(np.uint16).astype(np.uint32) << 16).view(np.float32)


def _align(n, a=ALIGN):
    return (n + a - 1) // a * a


class Tensor:
    """A named array; int8 and int16 tensors carry per-channel f32 scales along `axis`."""

    def __init__(self, name, array, scales=None, axis=0):
        array = np.ascontiguousarray(array)
        if array.dtype not in DTYPES:
            raise ValueError(f"tensor {name}: unsupported dtype {array.dtype}")
        if array.ndim > 4:
            raise ValueError(f"tensor {name}: rank {array.ndim} > 4")
        if len(name.encode()) >= NAME_BYTES:
            raise ValueError(f"tensor {name}: name longer than {NAME_BYTES - 1} bytes")
        self.name, self.array, self.axis = name, array, axis
        self.scales = None if scales is None else np.ascontiguousarray(scales, dtype=np.float32)


def write_blob(path, config: dict, tensors, metadata: dict = None):
    """Writes a version 3 blob; `metadata`: an optional JSON object."""
    names = [t.name for t in tensors]
    if len(set(names)) != len(names):
        raise ValueError("duplicate tensor names")
    config_bytes = json.dumps(config, sort_keys=True).encode()
    meta_bytes = b"" if metadata is None else json.dumps(metadata, allow_nan=False).encode()
    config_offset = HEADER_SIZE
    meta_offset = _align(config_offset + len(config_bytes), 8) if meta_bytes else 0
    table_offset = _align(max(config_offset + len(config_bytes), meta_offset + len(meta_bytes)), 8)
    data_offset = _align(table_offset + ENTRY_SIZE * len(tensors))

    chunks, entries, cursor = [], [], 0
    for t in tensors:
        off = cursor
        raw = t.array.tobytes()
        chunks.append((off, raw))
        cursor = _align(off + len(raw))
        scale_off, scale_count = 0, 0
        if t.scales is not None:
            scale_off, scale_count = cursor, t.scales.size
            chunks.append((scale_off, t.scales.tobytes()))
            cursor = _align(scale_off + t.scales.nbytes)
        dims = list(t.array.shape) + [0] * (4 - t.array.ndim)
        entries.append(_ENTRY.pack(t.name.encode(), DTYPES[t.array.dtype], t.array.ndim, *dims,
                                   off, len(raw), scale_off, scale_count, t.axis, 0))
    data_size = cursor
    file_size = data_offset + data_size

    body = bytearray(file_size - HEADER_SIZE)
    def put(pos, b):
        body[pos - HEADER_SIZE:pos - HEADER_SIZE + len(b)] = b
    put(config_offset, config_bytes)
    if meta_bytes:
        put(meta_offset, meta_bytes)
    put(table_offset, b"".join(entries))
    for off, raw in chunks:
        put(data_offset + off, raw)
    crc = zlib.crc32(body) & 0xFFFFFFFF
    header = _HEADER.pack(MAGIC, VERSION, HEADER_SIZE, file_size, ENDIAN_TAG,
                          FLAG_CANONICAL, config_offset, len(config_bytes), table_offset, len(tensors),
                          ENTRY_SIZE, data_offset, data_size, ALIGN, CHECKSUM_CRC32, crc,
                          meta_offset, len(meta_bytes))
    with open(path, "wb") as f:
        f.write(header)
        f.write(body)
    return file_size


def read_blob(path):
    """Python reader for tests and tools: returns (config dict, {name: array})."""
    config, tensors, _ = read_blob_tensors(path)
    return config, {t.name: t.array for t in tensors}


def read_blob_tensors(path):
    """(config dict, [Tensor] with their int8 scales, metadata dict or None), the
    tensors as stored (read_canonical in legacy_layout.py converts v1/v2)."""
    config, tensors, metadata, _ = read_blob_file(path)
    return config, tensors, metadata


def read_blob_file(path):
    """read_blob_tensors plus the format version."""
    with open(path, "rb") as f:
        data = f.read()
    h = _HEADER.unpack_from(data, 0)
    (magic, version, header_size, file_size, _tag, _flags, config_offset, config_size,
     table_offset, count, _esize, data_offset, _dsize, _align_, _kind, crc,
     meta_offset, meta_size) = h
    if magic != MAGIC or version not in VERSIONS or file_size != len(data):
        raise ValueError(f"{path}: not a hydra-rt blob (versions {VERSIONS}) of the right size")
    if zlib.crc32(data[header_size:]) & 0xFFFFFFFF != crc:
        raise ValueError(f"{path}: checksum mismatch")
    config = json.loads(data[config_offset:config_offset + config_size])
    inv = {v: k for k, v in DTYPES.items()}
    tensors = []
    for i in range(count):
        e = _ENTRY.unpack_from(data, table_offset + i * ENTRY_SIZE)
        name = e[0].rstrip(b"\0").decode()
        dtype, rank, dims, off, nbytes = inv[e[1]], e[2], e[3:7], e[7], e[8]
        scale_off, scale_count, axis = e[9], e[10], e[11]
        arr = np.frombuffer(data, dtype=dtype, count=nbytes // dtype.itemsize,
                            offset=data_offset + off).reshape(dims[:rank])
        scales = np.frombuffer(data, np.float32, scale_count, data_offset + scale_off) \
            if scale_count else None
        tensors.append(Tensor(name, arr, scales=scales, axis=axis))
    metadata = json.loads(data[meta_offset:meta_offset + meta_size]) if meta_size else None
    return config, tensors, metadata, version
