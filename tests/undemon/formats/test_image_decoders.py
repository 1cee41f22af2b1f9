"""undemon/formats/image.py's two PNG decoders: imagecodecs (8-bit gray / RGB / RGBA) and OpenCV (the rest,
and everything without imagecodecs) give the same pixels; what the fast path refuses still reads."""

from __future__ import annotations

import struct
import zlib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np
import pytest

from undemon.errors import BadInputError
from undemon.formats import image as image_module
from undemon.formats.image import NO_FAST_PNG_ENV, fast_png_decoder, read_image
from undemon.formats.image_check import png_layout


def _textured(h: int = 45, w: int = 70, channels: int = 3, seed: int = 0) -> np.ndarray:
    """A smooth gradient plus noise (compresses like a photo, not like pure noise)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w]
    base = (yy * 3 + xx * 2)[:, :, None] + rng.integers(0, 40, (h, w, channels))
    return (base % 256).astype(np.uint8)


def _with_opencv(monkeypatch: pytest.MonkeyPatch, path: Path) -> np.ndarray:
    with monkeypatch.context() as m:
        m.setenv(NO_FAST_PNG_ENV, "1")
        return read_image(path)


def _insert_chunk(png: bytes, ctype: bytes, payload: bytes) -> bytes:
    """``png`` with a chunk inserted right after IHDR (valid length and CRC)."""
    chunk = struct.pack(">I", len(payload)) + ctype + payload + struct.pack(">I", zlib.crc32(ctype + payload))
    return png[:33] + chunk + png[33:]


def test_imagecodecs_is_installed_and_used() -> None:
    # a default dependency: the fast path must be live in the test environment, or the
    # comparisons below would compare OpenCV with itself
    assert fast_png_decoder() is not None and fast_png_decoder().startswith("imagecodecs ")
    ok, buf = cv2.imencode(".png", _textured())
    assert ok and image_module._decode_png_fast(buf.tobytes()) is not None


@pytest.mark.parametrize("level", [0, 1, 9])
@pytest.mark.parametrize("kind", ["rgb", "rgba", "gray"])
def test_fast_and_opencv_decoders_agree(kind: str, level: int, tmp_path: Path,
                                        monkeypatch: pytest.MonkeyPatch) -> None:
    channels = {"rgb": 3, "rgba": 4, "gray": 1}[kind]
    pixels = _textured(channels=channels)
    if kind == "gray":
        pixels = pixels[:, :, 0]
    path = tmp_path / f"{kind}{level}.png"
    assert cv2.imwrite(str(path), pixels, [cv2.IMWRITE_PNG_COMPRESSION, level])
    assert image_module._decode_png_fast(path.read_bytes()) is not None  # really the fast path
    fast, slow = read_image(path), _with_opencv(monkeypatch, path)
    assert fast.dtype == slow.dtype == np.uint8 and fast.shape == slow.shape and fast.flags.c_contiguous
    np.testing.assert_array_equal(fast, slow)
    expected = pixels if kind == "gray" else pixels[:, :, 2::-1]  # the files hold BGR(A): RGB out, alpha dropped
    np.testing.assert_array_equal(fast, expected)


def test_synthetic_street_frame_decodes_identically(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from undemon.bench.prepare import synthetic_frames

    frame = synthetic_frames(tmp_path, 1, 128, 384)[0]
    np.testing.assert_array_equal(read_image(frame), _with_opencv(monkeypatch, frame))


def test_pngs_the_fast_path_refuses_still_read(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    rgb16 = (_textured().astype(np.uint16) * 257)
    bilevel = (_textured()[:, :, 0] > 128).astype(np.uint8) * 255
    cases = {"rgb16.png": (rgb16, []), "bilevel.png": (bilevel, [cv2.IMWRITE_PNG_BILEVEL, 1])}
    for name, (pixels, params) in cases.items():
        path = tmp_path / name
        assert cv2.imwrite(str(path), pixels, params)
        layout = png_layout(path.read_bytes())
        assert layout is not None and layout.bit_depth != 8
        assert image_module._decode_png_fast(path.read_bytes()) is None
        np.testing.assert_array_equal(read_image(path), _with_opencv(monkeypatch, path))
    assert read_image(tmp_path / "rgb16.png").dtype == np.uint16


def test_an_exif_chunk_sends_the_png_to_opencv(tmp_path: Path) -> None:
    """OpenCV applies a PNG's EXIF orientation; the fast path does not read it, so it steps aside."""
    ok, buf = cv2.imencode(".png", _textured())
    exif = b"MM\x00\x2a\x00\x00\x00\x08\x00\x00"  # a valid, empty big-endian TIFF header
    data = _insert_chunk(buf.tobytes(), b"eXIf", exif)
    layout = png_layout(data)
    assert layout is not None and layout.has_exif and not png_layout(buf.tobytes()).has_exif
    assert image_module._decode_png_fast(data) is None
    (tmp_path / "exif.png").write_bytes(data)
    np.testing.assert_array_equal(read_image(tmp_path / "exif.png"), _textured()[:, :, ::-1])


def test_without_the_fast_decoder_everything_reads(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "c.png"
    assert cv2.imwrite(str(path), _textured())
    monkeypatch.setattr(image_module, "_imagecodecs", lambda: None)  # as if it were not installed
    assert image_module._decode_png_fast(path.read_bytes()) is None
    np.testing.assert_array_equal(read_image(path), _textured()[:, :, ::-1])


def test_corrupt_image_data_is_a_clean_error(tmp_path: Path) -> None:
    """A PNG whose chunks are intact (lengths, CRCs) but whose compressed data is not: both
    decoders fail and the error names the file."""
    ok, buf = cv2.imencode(".png", _textured())
    data = bytearray(buf.tobytes())
    pos = data.find(b"IDAT")
    length = struct.unpack(">I", data[pos - 4:pos])[0]
    data[pos + 4:pos + 4 + length] = bytes(range(256)) * (length // 256) + bytes(length % 256)
    data[pos + 4 + length:pos + 8 + length] = struct.pack(">I", zlib.crc32(bytes(data[pos:pos + 4 + length])))
    (tmp_path / "bad.png").write_bytes(bytes(data))
    with pytest.raises(BadInputError, match="bad.png: not a readable image"):
        read_image(tmp_path / "bad.png")


def test_decoding_threads_give_the_same_pixels(tmp_path: Path) -> None:
    paths = []
    for i in range(6):
        paths.append(tmp_path / f"{i}.png")
        assert cv2.imwrite(str(paths[-1]), _textured(90, 140, seed=i))
    alone = [read_image(p) for p in paths]
    with ThreadPoolExecutor(3) as pool:
        together = list(pool.map(read_image, paths * 3))
    for i, image in enumerate(together):
        np.testing.assert_array_equal(image, alone[i % len(paths)])
