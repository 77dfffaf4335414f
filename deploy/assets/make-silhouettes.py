#!/usr/bin/env python3
"""Builds worker/assets/silhouettes/NotoEmoji-Silhouettes.ttf: the monochrome
Noto Emoji glyphs (OFL-1.1) that the built-in mask library rasterises.

Source: the npm package @fontsource/noto-emoji, whose woff2 files are slices of
one font split by Unicode range. Each needed slice is subset to the needed
emoji (outlines only, no layout tables), then the subsets are merged.

Usage: deploy/assets/make-silhouettes.py [NPM_PACKAGE_DIR] [WEIGHT]
       (defaults: /tmp/npm/node_modules/@fontsource/noto-emoji, 700)
The emoji list is read from worker/src/mask/shapes.rs.
"""
import json, os, re, sys, tempfile
from fontTools import subset
from fontTools.merge import Merger
from fontTools.ttLib import TTFont

PKG = sys.argv[1] if len(sys.argv) > 1 else "/tmp/npm/node_modules/@fontsource/noto-emoji"
WEIGHT = sys.argv[2] if len(sys.argv) > 2 else "700"
OUT = os.path.join(os.path.dirname(__file__), "../../worker/assets/silhouettes/NotoEmoji-Silhouettes.ttf")

SHAPES_RS = os.path.join(os.path.dirname(__file__), "../../worker/src/mask/shapes.rs")


def emoji():
    """The emoji of every built-in shape, read from the table in shapes.rs."""
    table = open(SHAPES_RS, encoding="utf-8").read()
    return [ord(c) for c in re.findall(r"s\(\"[^\"]+\", &\[[^\]]*\], '(.)'\)", table)]


def ranges(spec):
    for part in spec.split(","):
        a, _, b = part.strip()[2:].partition("-")
        yield int(a, 16), int(b or a, 16)


def main():
    wanted = sorted(set(emoji()))
    slices = json.load(open(os.path.join(PKG, "unicode.json")))
    by_slice = {}
    for cp in wanted:
        for key, spec in slices.items():
            if any(a <= cp <= b for a, b in ranges(spec)):
                by_slice.setdefault(key.strip("[]"), []).append(cp)
                break
        else:
            sys.exit(f"U+{cp:04X} is in no slice of {PKG}")
    tmp = tempfile.mkdtemp()
    parts = []
    for key, cps in sorted(by_slice.items()):
        src = os.path.join(PKG, "files", f"noto-emoji-{key}-{WEIGHT}-normal.woff2")
        font = TTFont(src)
        opts = subset.Options()
        opts.layout_features = []
        opts.drop_tables += ["GSUB", "GPOS", "GDEF", "STAT", "vhea", "vmtx", "gasp"]
        opts.name_IDs = [0, 1, 2, 3, 4, 5, 6]
        opts.notdef_outline = False
        opts.flavor = None
        s = subset.Subsetter(opts)
        s.populate(unicodes=cps)
        s.subset(font)
        path = os.path.join(tmp, f"{key}.ttf")
        font.flavor = None
        font.save(path)
        parts.append(path)
    merged = Merger().merge(parts)
    merged.save(OUT)
    have = set(TTFont(OUT).getBestCmap())
    missing = [f"U+{cp:04X}" for cp in wanted if cp not in have]
    print(f"{OUT}: {os.path.getsize(OUT)} bytes, {len(wanted) - len(missing)} emoji", "missing: " + " ".join(missing) if missing else "")


if __name__ == "__main__":
    main()
