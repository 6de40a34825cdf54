"""The dimensions an image file's header declares (PNG, JPEG, BMP, WebP, TIFF, PGM/PPM),
read without decoding the image: :func:`planecam.detect.detect` refuses photos beyond
:data:`MAX_IMAGE_PIXELS` before a decoder allocates them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

#: The most pixels of a photo :func:`detect` decodes (10^8, e.g. 12 000 x 8 000): larger ones,
#: by the dimensions their header declares, are listed as not loaded without being decoded.
MAX_IMAGE_PIXELS = 100_000_000


def _u16(b: bytes, big: bool) -> int:
    return int.from_bytes(b[:2], "big" if big else "little")


def _u32(b: bytes, big: bool) -> int:
    return int.from_bytes(b[:4], "big" if big else "little")


def image_dimensions(path: str | Path) -> tuple[int, int] | None:
    """(width, height) as the file's header declares them, for PNG, JPEG, BMP, WebP, TIFF and
    PGM/PPM, without decoding the image; None for another format or a header that says
    nothing usable (the decoder then decides)."""
    with open(path, "rb") as fh:
        head = fh.read(64)
        if head.startswith(b"\x89PNG\r\n\x1a\n") and head[12:16] == b"IHDR":
            return _u32(head[16:], True), _u32(head[20:], True)
        if head[:2] == b"BM" and len(head) >= 26:
            return _u32(head[18:], False), abs(int.from_bytes(head[22:26], "little", signed=True))
        if head[:4] == b"RIFF" and head[8:12] == b"WEBP":
            chunk = head[12:16]
            if chunk == b"VP8 ":
                return _u16(head[26:], False) & 0x3FFF, _u16(head[28:], False) & 0x3FFF
            if chunk == b"VP8L":
                bits = _u32(head[21:], False)
                return (bits & 0x3FFF) + 1, ((bits >> 14) & 0x3FFF) + 1
            if chunk == b"VP8X":
                w = int.from_bytes(head[24:27], "little") + 1
                return w, int.from_bytes(head[27:30], "little") + 1
            return None
        if head[:2] in (b"P2", b"P5", b"P3", b"P6"):
            fields = head[2:].split()
            nums = [f for f in fields if not f.startswith(b"#")][:2]
            if len(nums) == 2 and all(n.isdigit() for n in nums):
                return int(nums[0]), int(nums[1])
            return None
        if head[:4] in (b"II*\x00", b"MM\x00*"):
            return _tiff_dimensions(fh, head[:2] == b"MM", _u32(head[4:], head[:2] == b"MM"))
        if head[:2] == b"\xff\xd8":
            return _jpeg_dimensions(fh)
    return None


def _jpeg_dimensions(fh: Any) -> tuple[int, int] | None:
    fh.seek(2)
    for _ in range(10_000):  # markers before the frame header; a bound for hostile files
        b = fh.read(1)
        while b == b"\xff":
            b = fh.read(1)
        if not b:
            return None
        marker = b[0]
        if marker in (0x01, *range(0xD0, 0xD8)):
            continue  # markers without a length
        seg = fh.read(2)
        if len(seg) < 2:
            return None
        length = _u16(seg, True)
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            frame = fh.read(5)
            if len(frame) < 5:
                return None
            return _u16(frame[3:], True), _u16(frame[1:], True)
        if length < 2:
            return None
        fh.seek(length - 2, 1)
        if fh.read(1) != b"\xff":
            return None
        fh.seek(-1, 1)
    return None


def _tiff_dimensions(fh: Any, big: bool, offset: int) -> tuple[int, int] | None:
    fh.seek(offset)
    count = fh.read(2)
    if len(count) < 2:
        return None
    dims: dict[int, int] = {}
    for _ in range(min(_u16(count, big), 1000)):
        entry = fh.read(12)
        if len(entry) < 12:
            break
        tag, typ = _u16(entry, big), _u16(entry[2:], big)
        if tag in (256, 257):
            dims[tag] = _u16(entry[8:], big) if typ == 3 else _u32(entry[8:], big)
    if 256 in dims and 257 in dims:
        return dims[256], dims[257]
    return None
