"""Text in Drake's Meshcat, which has no text object: letters as a flat triangle mesh."""

from __future__ import annotations

import numpy as np


def text_mesh(text: str, height: float) -> tuple[np.ndarray, np.ndarray]:
    """The letters of ``text`` as a flat triangle mesh in z = 0, lower-left at the origin.

    Returns vertices (3, V) and faces (3, F): one quad (two triangles) per horizontal run
    of dark pixels of the text rasterised at 32 px per ``height``.
    """
    from PIL import Image, ImageDraw, ImageFont

    px = 32
    font = ImageFont.load_default(size=px)
    x0, y0, x1, y1 = ImageDraw.Draw(Image.new("L", (1, 1))).textbbox((0, 0), text, font=font)
    img = Image.new("L", (x1 - x0 + 2, y1 - y0 + 2), 0)
    ImageDraw.Draw(img).text((1 - x0, 1 - y0), text, fill=255, font=font)
    ink = np.asarray(img) > 127
    rows = ink.shape[0]
    verts, faces = [], []
    for r in range(rows):
        line = np.concatenate([[False], ink[r], [False]]).astype(np.int8)
        starts = np.flatnonzero(np.diff(line) == 1)
        ends = np.flatnonzero(np.diff(line) == -1)
        for a, b in zip(starts, ends):
            k = len(verts)
            top, bottom = rows - r, rows - r - 1  # image rows grow downwards
            verts += [(a, bottom), (b, bottom), (b, top), (a, top)]
            faces += [(k, k + 1, k + 2), (k, k + 2, k + 3)]
    v = np.zeros((3, len(verts)))
    if verts:
        v[:2] = np.asarray(verts, dtype=float).T * (height / px)
    return v, np.asarray(faces, dtype=np.int32).reshape(-1, 3).T
