"""PNG bytes from pixels (uwsnake.io.png.encode_png): what a PNG reader decodes."""

from __future__ import annotations

import io

import numpy as np
import pytest
from PIL import Image

from uwsnake.io.png import DPI, PNG_SIGNATURE, encode_png


def _image(alpha: int) -> np.ndarray:
    """A small RGBA test image: gradients in R and G, a block in B, uniform alpha."""
    height, width = 37, 53  # odd sizes: no row length that happens to be aligned
    pixels = np.zeros((height, width, 4), dtype=np.uint8)
    pixels[..., 0] = np.arange(width, dtype=np.uint8)[None, :] * 4
    pixels[..., 1] = np.arange(height, dtype=np.uint8)[:, None] * 6
    pixels[5:20, 10:40, 2] = 200
    pixels[..., 3] = alpha
    return pixels


def _decode(png: bytes) -> Image.Image:
    image = Image.open(io.BytesIO(png))
    image.load()
    return image


@pytest.mark.parametrize("level", [0, 1, 9])
def test_an_opaque_image_is_written_as_rgb_and_read_back_exactly(level):
    pixels = _image(alpha=255)
    png = encode_png(pixels, level=level)
    assert png.startswith(PNG_SIGNATURE)
    image = _decode(png)
    assert image.mode == "RGB"
    assert np.array_equal(np.asarray(image), pixels[..., :3])


def test_a_translucent_image_keeps_its_alpha():
    pixels = _image(alpha=255)
    pixels[3, 4, 3] = 17  # one pixel not opaque
    image = _decode(encode_png(pixels))
    assert image.mode == "RGBA"
    assert np.array_equal(np.asarray(image), pixels)


def test_rgb_input_and_the_resolution_written():
    pixels = _image(alpha=255)[..., :3]
    image = _decode(encode_png(pixels, dpi=300))
    assert np.array_equal(np.asarray(image), pixels)
    assert image.info["dpi"] == pytest.approx((300, 300), abs=0.02)  # pixels per metre
    assert _decode(encode_png(pixels)).info["dpi"] == pytest.approx((DPI, DPI), abs=0.02)


def test_bad_input_is_refused_by_name():
    with pytest.raises(ValueError, match=r"pixels of dtype float64"):
        encode_png(np.zeros((4, 4, 3)))
    with pytest.raises(ValueError, match=r"shape \(4, 4\)"):
        encode_png(np.zeros((4, 4), dtype=np.uint8))
    with pytest.raises(ValueError, match=r"level=10 is not a zlib compression level"):
        encode_png(np.zeros((4, 4, 3), dtype=np.uint8), level=10)
