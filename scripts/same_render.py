#!/usr/bin/python3
"""Whether two `ejectid render --out` folders hold the same film and truth.

  scripts/same_render.py OLD_DIR NEW_DIR

Compares every frame's pixels (decoded with OpenCV) and every other file of
case/ and truth/ byte for byte. Exit 0 when all match, 1 otherwise.
"""
import itertools
import pathlib
import sys

import cv2
import numpy as np


def frames(path):
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        sys.exit(f"{path}: cannot open the film")
    while True:
        ok, img = cap.read()
        if not ok:
            return
        yield img


def same_film(a, b):
    n = 0
    for n, (fa, fb) in enumerate(itertools.zip_longest(frames(a), frames(b)), start=1):
        if fa is None or fb is None:
            print(f"{b.name}: the {'old' if fa is None else 'new'} film ends at frame {n - 1}")
            return False
        if fa.shape != fb.shape or not np.array_equal(fa, fb):
            diff = np.abs(fa.astype(int) - fb.astype(int)).max() if fa.shape == fb.shape else "shape"
            print(f"{b.name}: frame {n - 1} differs (max |diff| {diff})")
            return False
    print(f"{b.name}: {n} frames, every pixel equal")
    return True


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    old, new = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    for d in (old, new):
        if not (d / "case" / "case.yaml").is_file() or not (d / "truth" / "film.json").is_file():
            sys.exit(f"{d}: not a complete render folder (case/case.yaml, truth/film.json)")
    ok = True
    names = sorted({p.relative_to(old) for p in old.rglob("*") if p.is_file()} |
                   {p.relative_to(new) for p in new.rglob("*") if p.is_file()})
    for rel in names:
        a, b = old / rel, new / rel
        if not a.is_file() or not b.is_file():
            print(f"{rel}: only in {'the new' if b.is_file() else 'the old'} folder")
            ok = False
        elif rel.suffix in (".mkv", ".avi"):
            ok = same_film(a, b) and ok
        elif a.read_bytes() != b.read_bytes():
            print(f"{rel}: differs")
            ok = False
        else:
            print(f"{rel}: byte-identical")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
