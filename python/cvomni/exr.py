"""Reading the depth maps of ``omni_render`` (OpenEXR) with numpy alone.

``read_exr(path)`` reads a single-part scan-line OpenEXR file of FLOAT, HALF or UINT channels without compression
or with ZIPS / ZIP compression (what the renderer writes: one FLOAT channel, ZIP), and returns an (H, W) array for
one channel or an (H, W, C) array with the channels in the file's (alphabetical) order. Other files (tiled,
multi-part, other compressions) raise ValueError naming what is not supported.
"""

from __future__ import annotations

import os
import struct
import zlib

import numpy as np

__all__ = ["read_exr"]

_MAGIC = b"\x76\x2f\x31\x01"
_PIXEL_TYPES = {0: np.dtype("<u4"), 1: np.dtype("<f2"), 2: np.dtype("<f4")}
_LINES = {0: 1, 2: 1, 3: 16}  # NO_COMPRESSION, ZIPS_COMPRESSION, ZIP_COMPRESSION: scan lines per chunk
_NAMES = {1: "RLE", 4: "PIZ", 5: "PXR24", 6: "B44", 7: "B44A", 8: "DWAA", 9: "DWAB"}


def _header(data: bytes, path):
    if data[:4] != _MAGIC:
        raise ValueError(f"{path} is not an OpenEXR file")
    flags = struct.unpack_from("<I", data, 4)[0]
    if flags & 0x200 or flags & 0x1000 or flags & 0x800:
        raise ValueError(f"{path}: tiled, deep or multi-part OpenEXR files are not supported")
    pos, attrs = 8, {}
    while True:
        end = data.index(b"\0", pos)
        name = data[pos:end].decode("latin-1")
        pos = end + 1
        if not name:
            return attrs, pos
        end = data.index(b"\0", pos)
        typ = data[pos:end].decode("latin-1")
        size = struct.unpack_from("<i", data, end + 1)[0]
        pos = end + 5
        if size < 0 or pos + size > len(data):
            raise ValueError(f"{path}: attribute {name} claims {size} bytes past the end of the file")
        attrs[name] = (typ, data[pos:pos + size])
        pos += size


def _channels(raw: bytes):
    out, pos = [], 0
    while raw[pos:pos + 1] not in (b"\0", b""):
        end = raw.index(b"\0", pos)
        name = raw[pos:end].decode("latin-1")
        ptype, _, _, xs, ys = struct.unpack_from("<iB3sii", raw, end + 1)
        if xs != 1 or ys != 1:
            raise ValueError(f"channel {name} is subsampled ({xs} x {ys}): not supported")
        out.append((name, ptype))
        pos = end + 1 + 16
    return out


def _unzip(packed: bytes, size: int) -> bytes:
    if len(packed) == size:  # stored uncompressed when compression would not shrink it
        return packed
    t = np.frombuffer(zlib.decompress(packed), dtype=np.uint8).copy()
    if t.size != size:
        raise ValueError(f"a ZIP chunk holds {t.size} bytes, {size} expected")
    t[1:] -= 128  # undo the predictor: t[i] = t[i-1] + t[i] - 128 (mod 256)
    t = np.cumsum(t, dtype=np.uint8)
    half = (size + 1) // 2
    out = np.empty(size, dtype=np.uint8)
    out[0::2] = t[:half]
    out[1::2] = t[half:]
    return out.tobytes()


def read_exr(path: str | os.PathLike) -> np.ndarray:
    """The pixels of an OpenEXR file: (H, W) for one channel, else (H, W, C); float32 for FLOAT, float16 for
    HALF, uint32 for UINT channels (a common type when they differ: float32). Raises ValueError for a damaged
    or unsupported file."""
    with open(path, "rb") as f:
        data = f.read()
    try:
        attrs, pos = _header(data, path)
        chans = _channels(attrs["channels"][1])
        comp = attrs["compression"][1][0]
        xmin, ymin, xmax, ymax = struct.unpack("<4i", attrs["dataWindow"][1])
    except (KeyError, struct.error, IndexError) as e:
        raise ValueError(f"{path}: damaged OpenEXR header ({e})") from None
    if comp not in _LINES:
        raise ValueError(f"{path}: {_NAMES.get(comp, comp)} compression is not supported (none, ZIPS or ZIP)")
    if not chans or any(p not in _PIXEL_TYPES for _, p in chans):
        raise ValueError(f"{path}: unsupported channel types {chans}")
    width, height = xmax - xmin + 1, ymax - ymin + 1
    if width <= 0 or height <= 0:
        raise ValueError(f"{path}: empty data window")
    lines = _LINES[comp]
    nchunks = (height + lines - 1) // lines
    offsets = np.frombuffer(data, dtype="<u8", count=nchunks, offset=pos)
    types = [_PIXEL_TYPES[p] for _, p in chans]
    line_bytes = sum(width * t.itemsize for t in types)
    common = types[0] if all(t == types[0] for t in types) else np.dtype(np.float32)
    out = np.empty((height, width, len(chans)), dtype=common)
    for off in offsets:
        if off + 8 > len(data):
            raise ValueError(f"{path}: a chunk offset points past the end of the file")
        y, size = struct.unpack_from("<ii", data, int(off))
        row0 = y - ymin
        n = min(lines, height - row0)
        if row0 < 0 or n <= 0 or size < 0 or off + 8 + size > len(data):
            raise ValueError(f"{path}: damaged chunk at offset {off}")
        packed = data[int(off) + 8:int(off) + 8 + size]
        raw = packed if comp == 0 else _unzip(packed, n * line_bytes)
        if len(raw) != n * line_bytes:
            raise ValueError(f"{path}: a chunk holds {len(raw)} bytes, {n * line_bytes} expected")
        buf = np.frombuffer(raw, dtype=np.uint8).reshape(n, line_bytes)
        col = 0
        for c, t in enumerate(types):
            w = width * t.itemsize
            out[row0:row0 + n, :, c] = buf[:, col:col + w].copy().view(t).reshape(n, width)
            col += w
    return out[:, :, 0] if len(chans) == 1 else out
