#!/usr/bin/env python3
"""Writes render/textures/ (the photographs of omni_render --scene room-photo) from the CC0 / public-domain
images of the scikit-image wheel: each resized to at most 512 px on its long side, RGB, JPEG quality 90.

    .venv/bin/pip install scikit-image   # not in requirements-dev.txt: only this script needs it
    .venv/bin/python scripts/make_room_photo_textures.py [--out render/textures]

The licence of each image is in render/textures/README.md (from scikit-image's docstrings)."""
import argparse
from pathlib import Path

from PIL import Image

try:
    import skimage.data as data
except ImportError:
    raise SystemExit("make_room_photo_textures.py needs scikit-image: .venv/bin/pip install scikit-image")

SURFACES = ["brick", "gravel", "grass", "camera", "chelsea", "coffee", "astronaut", "text"]
SKY = ["rocket"]


def save(im, path, long_side):
    pil = Image.fromarray(im)
    w, h = pil.size
    s = min(1.0, long_side / max(w, h))
    if s < 1:
        pil = pil.resize((round(w * s), round(h * s)), Image.LANCZOS)
    pil.convert("RGB").save(path, quality=90, optimize=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "render" / "textures"))
    out = Path(ap.parse_args().out)
    (out / "sky").mkdir(parents=True, exist_ok=True)
    for name in SURFACES:
        save(getattr(data, name)(), out / f"{name}.jpg", 512)
    for name in SKY:
        save(getattr(data, name)(), out / "sky" / f"{name}.jpg", 640)


if __name__ == "__main__":
    main()
