"""Forges film files (checkpoints) whose checksums are right but whose header
says something else, to check that readFilmFile refuses what it cannot
place. Works on uncompressed films (checkpoints): it re-serialises the EXR
header, recomputes the header checksum (FNV-1a 64 over the header text, the
interleaved RGB floats, the sample counts and the finished-tile flags) and
the trailing RTFILMCK checksum of all bytes (src/image/film_file.cpp)."""
import struct

MASK = 0xFFFFFFFFFFFFFFFF


def fnv1a64(data, h=0xCBF29CE484222325):
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & MASK
    return h


def _attributes(data):
    at, attributes = 8, []
    while data[at] != 0:
        end = data.index(b"\0", at)
        name = data[at:end].decode()
        at = end + 1
        end = data.index(b"\0", at)
        kind = data[at:end].decode()
        at = end + 1
        size = struct.unpack_from("<i", data, at)[0]
        at += 4
        attributes.append([name, kind, data[at:at + size]])
        at += size
    return attributes, at + 1


def _c_int(x):
    x &= 0xFFFFFFFF
    return x - (1 << 32) if x >= 1 << 31 else x


def forge(source, target, lines=None, tiles=None):
    """Copies film `source` to `target` with header lines replaced
    ({index: text}; 1 kind, 7 "k/n", 8 tile size) and/or the tile list."""
    data = open(source, "rb").read()
    assert data[-16:-8] == b"RTFILMCK", "not a film file"
    data = data[:-16]
    attributes, header_end = _attributes(data)
    named = {a[0]: a for a in attributes}
    x0, y0, x1, y1 = struct.unpack("<4i", named["dataWindow"][2])
    width, height = x1 - x0 + 1, y1 - y0 + 1
    assert named["compression"][2][0] == 0, "only uncompressed films (checkpoints)"
    channels, listing, at = [], named["channels"][2], 0
    while listing[at] != 0:
        end = listing.index(b"\0", at)
        channels.append(listing[at:end].decode())
        at = end + 1 + 16
    offsets = struct.unpack_from(f"<{height}Q", data, header_end)
    planes = {c: bytearray() for c in channels}
    for offset in offsets:
        at = offset + 8
        for c in channels:
            planes[c] += data[at:at + 4 * width]
            at += 4 * width
    text = named["raytracer:film"][2].decode().split("\n")
    for index, value in (lines or {}).items():
        text[index] = value
    tile_list = tiles if tiles is not None else named["raytracer:tiles"][2].decode()
    # The flags as the reader builds them (C int arithmetic, as TileGrid's).
    size = int(text[8])
    columns = _c_int(width + size - 1) // size if size > 0 else 0
    rows = _c_int(height + size - 1) // size if size > 0 else 0
    flags = bytearray(max(_c_int(columns * rows), 0) if columns > 0 and rows > 0 else 0)
    for item in filter(None, tile_list.split(",")):
        first, _, last = item.partition("-")
        for t in range(int(first), int(last or first) + 1):
            if t < len(flags):
                flags[t] = 1
    rgb = bytearray()
    for i in range(width * height):
        for c in ("R", "G", "B"):
            rgb += planes[c][4 * i:4 * i + 4]
    header = "\n".join(text)
    checksum = fnv1a64(flags, fnv1a64(planes["samples"], fnv1a64(rgb, fnv1a64(header.encode()))))
    named["raytracer:film"][2] = header.encode()
    named["raytracer:tiles"][2] = tile_list.encode()
    named["raytracer:checksum"][2] = f"{checksum:016x}".encode()
    serialised = b"".join(n.encode() + b"\0" + k.encode() + b"\0" + struct.pack("<i", len(v)) + v
                          for n, k, v in attributes) + b"\0"
    shift = len(serialised) - (header_end - 8)
    body = (data[:8] + serialised + struct.pack(f"<{height}Q", *[o + shift for o in offsets]) +
            data[header_end + 8 * height:])
    open(target, "wb").write(body + b"RTFILMCK" + struct.pack("<Q", fnv1a64(body)))
